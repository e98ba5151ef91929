#include "vhgrasp/quality/force_closure.hpp"

#include <Eigen/SVD>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

#include "vhgrasp/core/error.hpp"

namespace vhgrasp::quality {
namespace {

/// Strictness margin of "inside": wrench coordinates are O(1) (unit forces, λ-scaled torques).
constexpr double kInsideTolerance = 1e-9;

}  // namespace

HullQuality HullTest(const Eigen::Matrix<double, 6, Eigen::Dynamic>& wrenches, bool with_volume) {
  HullQuality q;
  const auto n = static_cast<int>(wrenches.cols());
  if (n < 7) {
    q.diagnostic = std::to_string(n) + " wrenches cannot enclose the origin in 6-D (at least 7 are needed)";
    return q;
  }
  if (!wrenches.allFinite()) {
    q.diagnostic = "non-finite wrench";
    return q;
  }
  // Row-major copy: qhull reads points as consecutive coordinates.
  std::vector<coordT> points(static_cast<std::size_t>(6 * n));
  for (int i = 0; i < n; ++i) {
    for (int d = 0; d < 6; ++d) points[static_cast<std::size_t>(6 * i + d)] = wrenches(d, i);
  }
  // First without pre-merging ("Q0": qhull's default in 6-D is exact pre-merging, "Qx", which took 3.5× as
  // long on a closing's 48 wrenches: 8.2 vs 2.3 ms); when qhull hits a precision or topology error on a
  // nearly flat set (thin hulls are common: tiny patches give tiny torques), retry with joggled input ("QJ",
  // fixed seed: deterministic).
  for (const char* flags : {"qhull Q0 Qt", "qhull QJ"}) {
    // qhull's messages go to a memory buffer, not to a file or the terminal.
    char* messages = nullptr;
    std::size_t message_size = 0;
    FILE* err = open_memstream(&messages, &message_size);
    qhT qh_storage;
    qhT* qh = &qh_storage;
    qh_zero(qh, err);
    std::string command = flags;
    const int status = qh_new_qhull(qh, 6, n, points.data(), False, command.data(), nullptr, err);
    if (status == 0) {
      if (with_volume) {
        qh_getarea(qh, qh->facet_list);
        q.volume = qh->totvol;
      }
      double worst = std::numeric_limits<double>::infinity();
      facetT* facet = nullptr;
      q.facets = 0;
      FORALLfacets {
        // Outward unit normal: normal·x + offset = 0 on the facet; the origin's signed distance is the
        // offset.
        worst = std::min(worst, -facet->offset);
        ++q.facets;
      }
      q.force_closure = worst > kInsideTolerance;
      q.epsilon = q.force_closure ? worst : 0.0;
      q.diagnostic.clear();
    }
    qh_freeqhull(qh, !qh_ALL);
    int curlong = 0;
    int totlong = 0;
    qh_memfreeshort(qh, &curlong, &totlong);
    std::fclose(err);
    const std::string text = messages ? std::string(messages, message_size) : std::string();
    std::free(messages);
    if (status == 0) return q;
    const auto code = text.find("QH");
    q.diagnostic = "qhull found no full-dimensional hull (degenerate or flat wrenches)" +
                   (code == std::string::npos ? std::string() : ": " + text.substr(code, 6));
    // A flat input (QH6154) stays flat when joggled by 1e-11; only retry precision and topology errors.
    if (text.find("QH6154") != std::string::npos || text.find("QH6214") != std::string::npos) break;
  }
  return q;
}

namespace {

/// max cᵀx s.t. A x = b, x ≥ 0, with b ≥ 0 and the objective bounded: a two-phase dense tableau simplex with
/// Bland's rule (smallest index enters and leaves), which cannot cycle — these problems are highly
/// degenerate (six of their seven right-hand sides are 0). Returns false when infeasible.
bool SimplexMax(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const Eigen::VectorXd& c, double* value) {
  constexpr double kTol = 1e-11;
  const Eigen::Index m = A.rows();
  const Eigen::Index n = A.cols();
  const Eigen::Index cols = n + m;  // structural, then one artificial per row; the last column is the rhs
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(m, cols + 1);
  T.leftCols(n) = A;
  T.block(0, n, m, m).setIdentity();
  T.col(cols) = b;
  std::vector<Eigen::Index> basis(static_cast<std::size_t>(m));
  for (Eigen::Index i = 0; i < m; ++i) basis[static_cast<std::size_t>(i)] = n + i;

  // Runs the simplex for the cost vector `cost` over the columns [0, allowed); false if it did not stop.
  const auto optimize = [&](const Eigen::VectorXd& cost, Eigen::Index allowed) {
    for (int iteration = 0; iteration < 100 * static_cast<int>(cols); ++iteration) {
      // Reduced costs z_j − c_j = c_Bᵀ T_j − c_j; the first negative one enters.
      Eigen::Index enter = -1;
      for (Eigen::Index j = 0; j < allowed && enter < 0; ++j) {
        double z = -cost(j);
        for (Eigen::Index i = 0; i < m; ++i) z += cost(basis[static_cast<std::size_t>(i)]) * T(i, j);
        if (z < -kTol) enter = j;
      }
      if (enter < 0) return true;
      Eigen::Index leave = -1;
      double best = std::numeric_limits<double>::infinity();
      for (Eigen::Index i = 0; i < m; ++i) {
        if (T(i, enter) <= kTol) continue;
        const double ratio = T(i, cols) / T(i, enter);
        if (ratio < best - kTol ||
            (ratio <= best + kTol && leave >= 0 &&
             basis[static_cast<std::size_t>(i)] < basis[static_cast<std::size_t>(leave)])) {
          best = std::min(best, ratio);
          leave = i;
        }
      }
      if (leave < 0) return true;  // unbounded: cannot happen for the force-closure program
      T.row(leave) /= T(leave, enter);
      for (Eigen::Index i = 0; i < m; ++i) {
        if (i != leave && T(i, enter) != 0.0) T.row(i) -= T(i, enter) * T.row(leave);
      }
      basis[static_cast<std::size_t>(leave)] = enter;
    }
    return false;
  };
  // Phase I: minimize the artificials' sum.
  Eigen::VectorXd phase1 = Eigen::VectorXd::Zero(cols);
  phase1.tail(m).setConstant(-1.0);
  if (!optimize(phase1, cols)) return false;
  double infeasibility = 0.0;
  for (Eigen::Index i = 0; i < m; ++i) {
    if (basis[static_cast<std::size_t>(i)] >= n) infeasibility += T(i, cols);
  }
  if (infeasibility > 1e-9) return false;
  // Drive artificials at level 0 out of the basis where a structural column allows it (else the row is
  // redundant and its artificial stays at 0: artificials never enter in phase II).
  for (Eigen::Index i = 0; i < m; ++i) {
    if (basis[static_cast<std::size_t>(i)] < n) continue;
    for (Eigen::Index j = 0; j < n; ++j) {
      if (std::abs(T(i, j)) > 1e-9) {
        T.row(i) /= T(i, j);
        for (Eigen::Index k = 0; k < m; ++k) {
          if (k != i && T(k, j) != 0.0) T.row(k) -= T(k, j) * T.row(i);
        }
        basis[static_cast<std::size_t>(i)] = j;
        break;
      }
    }
  }
  Eigen::VectorXd phase2 = Eigen::VectorXd::Zero(cols);
  phase2.head(n) = c;
  if (!optimize(phase2, n)) return false;
  double v = 0.0;
  for (Eigen::Index i = 0; i < m; ++i) v += phase2(basis[static_cast<std::size_t>(i)]) * T(i, cols);
  *value = v;
  return true;
}

}  // namespace

bool LinearProgramTest(const Eigen::Matrix<double, 6, Eigen::Dynamic>& wrenches, double* optimum) {
  const Eigen::Index count = wrenches.cols();
  if (optimum) *optimum = -1.0;
  if (count < 7 || !wrenches.allFinite()) return false;
  // Interior needs the wrenches to span R⁶. (Not from W Wᵀ's eigenvalues: squaring loses the precision that
  // tells rank 5 — two point contacts — from rank 6.)
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(wrenches);
  const auto& s = svd.singularValues();
  if (!(s(5) > 1e-9 * s(0))) return false;
  // max t s.t. Σαᵢwᵢ = 0, Σαᵢ = 1, αᵢ ≥ t; with αᵢ = βᵢ + t, βᵢ ≥ 0 and t ≥ 0 (only t > 0 matters):
  //   Σβᵢwᵢ + t·Σwᵢ = 0,  Σβᵢ + n·t = 1.
  Eigen::MatrixXd A(7, count + 1);
  A.topLeftCorner(6, count) = wrenches;
  A.topRightCorner(6, 1) = wrenches.rowwise().sum();
  A.bottomLeftCorner(1, count).setOnes();
  A(6, count) = static_cast<double>(count);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(7);
  b(6) = 1.0;
  Eigen::VectorXd c = Eigen::VectorXd::Zero(count + 1);
  c(count) = 1.0;
  double t = 0.0;
  if (!SimplexMax(A, b, c, &t)) return false;  // infeasible: the origin is outside the hull
  if (optimum) *optimum = t;
  return t > 1e-9;
}

ForceClosureResult EvaluateForceClosure(const std::vector<Contact>& contacts, const Eigen::Vector3d& o,
                                        double lambda, const FrictionModel& friction) {
  const auto w = ContactWrenches(contacts, o, lambda, friction);
  ForceClosureResult r;
  r.wrenches = static_cast<int>(w.cols());
  const HullQuality hull = HullTest(w, true);
  r.force_closure = hull.force_closure;
  r.epsilon = hull.epsilon;
  r.hull_volume = hull.volume;
  r.diagnostic = hull.diagnostic;
  r.lp_force_closure = LinearProgramTest(w);
  return r;
}

}  // namespace vhgrasp::quality
