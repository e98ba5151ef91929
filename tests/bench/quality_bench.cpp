// Ground-truth benchmarks: one closing, one force-closure test (LP and hull) and one P_G (N = 30) with the
// five-finger hand on a 16 k-face cylinder mesh.

#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>

#include "vhgrasp/hand/closer.hpp"
#include "vhgrasp/quality/force_closure.hpp"
#include "vhgrasp/quality/grasp_quality.hpp"

namespace {

/// A closed cylinder along x with `segments` around and `rings` along: 4·segments·rings faces on the side.
vhgrasp::TriangleMesh Cylinder(double r, double len, const Eigen::Vector3d& c, int segments, int rings) {
  vhgrasp::TriangleMesh m;
  const int nv = segments * (rings + 1) + 2;
  m.vertices.resize(3, nv);
  for (int k = 0; k <= rings; ++k) {
    for (int i = 0; i < segments; ++i) {
      const double a = 2 * std::numbers::pi * i / segments;
      m.vertices.col(k * segments + i) =
          (c + Eigen::Vector3d(-0.5 * len + len * k / rings, r * std::cos(a), r * std::sin(a))).cast<float>();
    }
  }
  const int lo = nv - 2;
  const int hi = nv - 1;
  m.vertices.col(lo) = (c - Eigen::Vector3d(0.5 * len, 0, 0)).cast<float>();
  m.vertices.col(hi) = (c + Eigen::Vector3d(0.5 * len, 0, 0)).cast<float>();
  std::vector<Eigen::Vector3i> faces;
  for (int k = 0; k < rings; ++k) {
    for (int i = 0; i < segments; ++i) {
      const int a0 = k * segments + i, b0 = k * segments + (i + 1) % segments;
      const int a1 = a0 + segments, b1 = b0 + segments;
      faces.emplace_back(a0, b0, b1);
      faces.emplace_back(a0, b1, a1);
    }
  }
  for (int i = 0; i < segments; ++i) {
    faces.emplace_back(lo, (i + 1) % segments, i);
    faces.emplace_back(hi, rings * segments + i, rings * segments + (i + 1) % segments);
  }
  m.faces.resize(3, static_cast<Eigen::Index>(faces.size()));
  for (std::size_t f = 0; f < faces.size(); ++f) m.faces.col(static_cast<Eigen::Index>(f)) = faces[f];
  return m;
}

struct Fixture {
  vhgrasp::hand::HandModel hand =
      vhgrasp::hand::HandModel::Load(std::string(VHGRASP_DATA_DIR) + "/hands/armar6.json");
  Eigen::Vector3d centre{0, 0, 0.0305};
  vhgrasp::TriangleMesh mesh = Cylinder(0.03, 0.2, centre, 128, 62);  // 16 128 faces
  vhgrasp::meshing::CollisionMesh object{mesh};
  double lambda = vhgrasp::quality::TorqueScale(mesh, centre);
};

const Fixture& Get() {
  static const Fixture f;
  return f;
}

void BM_CloseFiveFingerHand(benchmark::State& state) {
  const Fixture& f = Get();
  const vhgrasp::hand::Closer closer(f.hand);
  int queries = 0;
  for (auto _ : state) {
    const auto r = closer.Close(f.object, Eigen::Isometry3d::Identity());
    queries = r.distance_queries;
    benchmark::DoNotOptimize(r);
  }
  state.counters["faces"] = static_cast<double>(f.mesh.num_faces());
  state.counters["distance_queries"] = queries;
}
BENCHMARK(BM_CloseFiveFingerHand)->Unit(benchmark::kMillisecond);

void BM_ForceClosure(benchmark::State& state) {
  const Fixture& f = Get();
  const auto closing = vhgrasp::hand::Closer(f.hand).Close(f.object, Eigen::Isometry3d::Identity());
  const auto w = vhgrasp::quality::ContactWrenches(closing.contacts, f.centre, f.lambda, f.hand.friction());
  const bool hull = state.range(0) == 1;
  for (auto _ : state) {
    if (hull) {
      benchmark::DoNotOptimize(vhgrasp::quality::HullTest(w));
    } else {
      benchmark::DoNotOptimize(vhgrasp::quality::LinearProgramTest(w));
    }
  }
  state.counters["wrenches"] = static_cast<double>(w.cols());
  state.SetLabel(hull ? "hull (qhull)" : "linear program (simplex)");
}
BENCHMARK(BM_ForceClosure)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

/// P_G with N = 30 of the fixture's grasp; without the nominal hull as vhgrasp-eval labels candidates (its
/// ε skipped).
void PG30(benchmark::State& state, bool nominal_hull) {
  const Fixture& f = Get();
  const vhgrasp::ThreadPool pool(static_cast<int>(state.range(0)));
  vhgrasp::quality::GraspEvaluator::Options o;
  o.nominal_hull = nominal_hull;
  const vhgrasp::quality::GraspEvaluator evaluator(f.hand, f.object, f.centre, f.lambda, o);
  double p_g = 0.0;
  for (auto _ : state) p_g = evaluator.Evaluate(Eigen::Isometry3d::Identity(), std::nullopt, &pool).p_g;
  state.counters["p_g"] = p_g;
}
void BM_PG30(benchmark::State& state) { PG30(state, true); }
void BM_PG30NoNominalHull(benchmark::State& state) { PG30(state, false); }
BENCHMARK(BM_PG30)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PG30NoNominalHull)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
