#include "vhgrasp/quality/force_closure.hpp"

#include <nlopt.h>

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

HullQuality HullTest(const Eigen::Matrix<double, 6, Eigen::Dynamic>& wrenches) {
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
  // First exact merging ("Qt"); when qhull hits a precision or topology error on a nearly flat set (thin
  // hulls are common: tiny patches give tiny torques), retry with joggled input ("QJ", fixed seed:
  // deterministic).
  for (const char* flags : {"qhull Qt", "qhull QJ"}) {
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
      qh_getarea(qh, qh->facet_list);
      q.volume = qh->totvol;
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

struct LpData {
  const Eigen::Matrix<double, 6, Eigen::Dynamic>* w;
};

/// Minimizes −t.
double Objective(unsigned n, const double* x, double* grad, void* /*data*/) {
  if (grad) {
    for (unsigned j = 0; j + 1 < n; ++j) grad[j] = 0.0;
    grad[n - 1] = -1.0;
  }
  return -x[n - 1];
}

/// Σαᵢwᵢ = 0 (6 rows) and Σαᵢ − 1 = 0.
void Equalities(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  const auto& w = *static_cast<LpData*>(data)->w;
  const unsigned count = n - 1;
  for (unsigned r = 0; r < 6; ++r) {
    double s = 0.0;
    for (unsigned i = 0; i < count; ++i) s += w(r, i) * x[i];
    result[r] = s;
  }
  double total = 0.0;
  for (unsigned i = 0; i < count; ++i) total += x[i];
  result[6] = total - 1.0;
  if (grad) {
    for (unsigned r = 0; r < m; ++r) {
      for (unsigned j = 0; j < n; ++j) grad[r * n + j] = 0.0;
    }
    for (unsigned r = 0; r < 6; ++r) {
      for (unsigned i = 0; i < count; ++i) grad[r * n + i] = w(r, i);
    }
    for (unsigned i = 0; i < count; ++i) grad[6 * n + i] = 1.0;
  }
}

/// t − αᵢ ≤ 0.
void Inequalities(unsigned m, double* result, unsigned n, const double* x, double* grad, void* /*data*/) {
  for (unsigned i = 0; i < m; ++i) result[i] = x[n - 1] - x[i];
  if (grad) {
    for (unsigned i = 0; i < m; ++i) {
      for (unsigned j = 0; j < n; ++j) grad[i * n + j] = 0.0;
      grad[i * n + i] = -1.0;
      grad[i * n + n - 1] = 1.0;
    }
  }
}

}  // namespace

bool LinearProgramTest(const Eigen::Matrix<double, 6, Eigen::Dynamic>& wrenches, double* optimum) {
  const auto count = static_cast<unsigned>(wrenches.cols());
  if (optimum) *optimum = -1.0;
  if (count < 7 || !wrenches.allFinite()) return false;
  // Interior needs the wrenches to span R⁶.
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(wrenches);
  const auto& s = svd.singularValues();
  if (!(s(5) > 1e-9 * s(0))) return false;

  const unsigned n = count + 1;  // α, then t
  std::vector<double> lo(n, 0.0);
  std::vector<double> hi(n, 1.0);
  lo[n - 1] = -1.0;
  std::vector<double> x(n, 1.0 / count);
  x[n - 1] = 0.0;
  LpData data{&wrenches};
  nlopt_opt opt = nlopt_create(NLOPT_LD_SLSQP, n);
  nlopt_set_lower_bounds(opt, lo.data());
  nlopt_set_upper_bounds(opt, hi.data());
  nlopt_set_min_objective(opt, Objective, nullptr);
  const std::vector<double> eq_tol(7, 1e-12);
  const std::vector<double> in_tol(count, 1e-12);
  nlopt_add_equality_mconstraint(opt, 7, Equalities, &data, eq_tol.data());
  nlopt_add_inequality_mconstraint(opt, count, Inequalities, nullptr, in_tol.data());
  nlopt_set_ftol_abs(opt, 1e-14);
  nlopt_set_xtol_abs1(opt, 1e-14);
  nlopt_set_maxeval(opt, 2000);
  double value = 0.0;
  const nlopt_result result = nlopt_optimize(opt, x.data(), &value);
  nlopt_destroy(opt);
  if (result < 0 && result != NLOPT_ROUNDOFF_LIMITED) return false;
  // Accept t* only for a feasible point: the equalities must hold.
  Eigen::Map<const Eigen::VectorXd> alpha(x.data(), count);
  const double residual = (wrenches * alpha).norm() + std::abs(alpha.sum() - 1.0);
  const double t = x[n - 1];
  if (optimum) *optimum = residual < 1e-8 ? t : -1.0;
  return residual < 1e-8 && t > 1e-9;
}

ForceClosureResult EvaluateForceClosure(const std::vector<Contact>& contacts, const Eigen::Vector3d& o,
                                        double lambda, const FrictionModel& friction) {
  const auto w = ContactWrenches(contacts, o, lambda, friction);
  ForceClosureResult r;
  r.wrenches = static_cast<int>(w.cols());
  const HullQuality hull = HullTest(w);
  r.force_closure = hull.force_closure;
  r.epsilon = hull.epsilon;
  r.hull_volume = hull.volume;
  r.diagnostic = hull.diagnostic;
  r.lp_force_closure = LinearProgramTest(w);
  return r;
}

}  // namespace vhgrasp::quality
