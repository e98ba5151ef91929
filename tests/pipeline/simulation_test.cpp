// pipeline::PerceiveSimulatedScene: sim::SceneSimulator's scene through the pipeline's S1–S3 with simulated
// touches.
#include "vhgrasp/pipeline/simulation.hpp"

#include <gtest/gtest.h>

#include <iostream>
#include <map>

#include "test_meshes.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/sim/object_generator.hpp"
#include "vhgrasp/sim/object_library.hpp"
#include "vhgrasp/sim/surface_error.hpp"

namespace vhgrasp::pipeline {
namespace {

const sim::SimObject& CylinderObject() {
  static const sim::SimObject object = sim::ObjectLibrary().Prepare(
      sim::ObjectGenerator().Generate(1, 1, sim::ObjectKind::kCylinder).mesh, "cylinder");
  return object;
}

const hand::HandModel& Armar6() {
  static const hand::HandModel hand =
      hand::HandModel::Load(std::string(VHGRASP_DATA_DIR) + "/hands/armar6.json");
  return hand;
}

/// One scene per pool size (0: every CPU), shared by the scene tests (about a second each).
const SimulatedPerception& CylinderScene(int threads = 0) {
  static std::map<int, SimulatedPerception> scenes;
  auto it = scenes.find(threads);
  if (it == scenes.end()) {
    Pipeline::Options o;
    o.exploration.touches = 3;
    // The touch loop as the paper has it: the symmetry completion brings this lying cylinder's one-view
    // estimate to 3.9 mm, where three touches no longer lower it (4.1 mm).
    o.segmenter.symmetry = false;
    const ThreadPool pool(threads);
    RunArgs args;
    args.pool = &pool;
    it = scenes
             .emplace(threads, PerceiveSimulatedScene(Pipeline(Armar6(), o), sim::SceneSimulator(),
                                                      CylinderObject(), 4, SimulationOptions{}, args))
             .first;
  }
  return it->second;
}

TEST(SimulatedScene, TouchesGoToTheUnseenSideAndLowerTheErrorThere) {
  const SimulatedPerception& p = CylinderScene();
  SCOPED_TRACE(p.Report());
  const Estimate& e = p.estimate;
  ASSERT_EQ(e.exploration.contacts.size(), 3u);
  ASSERT_EQ(p.errors.size(), 4u);
  ASSERT_EQ(p.touch_outcomes.size(), e.exploration.attempts.size());
  const Eigen::Isometry3d T_WC = e.scene.T_CW.inverse();
  const Eigen::Vector3d sensor_W = T_WC.translation();
  for (std::size_t i = 0; i < e.exploration.attempts.size(); ++i) {
    const exploration::TouchAttempt& a = e.exploration.attempts[i];
    // The planner's targets face away from the camera on the estimate...
    EXPECT_LT((-a.target.approach).dot(sensor_W - a.target.point), 0.0);
    if (!a.contact) continue;
    // ...and the touches land where the true surface faces away from it too (the simulator's normal, in C).
    const sim::TouchOutcome& t = p.touch_outcomes[i];
    ASSERT_EQ(t.result, sim::TouchResult::kTouched);
    ASSERT_TRUE(t.contact.normal.has_value());
    EXPECT_LT(t.contact.normal->dot(-t.contact.point), 0.0);  // the sensor is the origin of C
  }
  // (With the free space the one-view estimate starts closer — 5.8 mm here, 20 % better than without — so the
  // touches' share is smaller than before: 19 %.)
  EXPECT_LT(p.errors[3].unseen_mean_m, 0.85 * p.errors[0].unseen_mean_m);
  EXPECT_LT(p.errors[3].all_mean_m, p.errors[0].all_mean_m);
  // The GP was given no normals (a robot does not sense them), the CSV contacts neither.
  for (const Contact& c : e.exploration.contacts) EXPECT_FALSE(c.normal.has_value());
  for (const Contact& c : p.contacts_C) EXPECT_FALSE(c.normal.has_value());
}

TEST(SimulatedScene, FreeSpaceAndSymmetryBringTheOneViewEstimateOfGeneratedObjectsCloserToTheTruth) {
  // A box, a ball and a fruit-like ellipsoid (generated, validation seed 9001), one view, no touch: the
  // default estimate (free space and the symmetry completion) against the paper's one-view estimate, the
  // free space alone, and the free space's distances to the observed points only (no shadow). Errors: mean
  // distance of the true surface's unseen side to the estimate.
  struct Case {
    sim::ObjectKind kind;
    double on_m = 0, off_m = 0, free_space_m = 0, no_shadow_m = 0, on_volume = 0, off_volume = 0;
  };
  std::vector<Case> cases = {
      {sim::ObjectKind::kBox}, {sim::ObjectKind::kSphere}, {sim::ObjectKind::kEllipsoid}};
  const ThreadPool pool(0);
  RunArgs args;
  args.pool = &pool;
  for (Case& c : cases) {
    const sim::SimObject object = sim::ObjectLibrary().Prepare(
        sim::ObjectGenerator().Generate(9001, 0, c.kind).mesh, std::string(sim::ToString(c.kind)));
    const auto error = [&](int free_space_points, bool shadow, bool symmetry) {
      Pipeline::Options o;
      o.segmenter.free_space_points = free_space_points;
      o.segmenter.free_space_shadow = shadow;
      o.segmenter.symmetry = symmetry;
      const SimulatedPerception p =
          PerceiveSimulatedScene(Pipeline(Armar6(), o), sim::SceneSimulator(), object, 2, {}, args);
      return p.errors.at(0);
    };
    const sim::EstimateError on = error(1000, true, true), off = error(0, true, false),
                             free_space = error(1000, true, false), no_shadow = error(1000, false, false);
    c = {c.kind,
         on.unseen_mean_m,
         off.unseen_mean_m,
         free_space.unseen_mean_m,
         no_shadow.unseen_mean_m,
         on.volume_ratio,
         off.volume_ratio};
  }
  const Case& box = cases[0];
  const Case& ball = cases[1];
  const Case& fruit = cases[2];
  for (const Case& c : cases) {
    std::cout << sim::ToString(c.kind) << ": unseen-side error on " << 1000 * c.on_m << " mm, off "
              << 1000 * c.off_m << " mm, free space alone " << 1000 * c.free_space_m
              << " mm, free space without the shadow " << 1000 * c.no_shadow_m << " mm; volume "
              << c.on_volume << " vs " << c.off_volume << "\n";
  }
  // The box's one-view blob reaches far beyond its hidden faces; the free space takes much of that away and
  // the mirror images of its seen faces put the hidden ones in place.
  EXPECT_LT(box.on_m, 0.5 * box.off_m) << box.on_m << " vs " << box.off_m;
  EXPECT_LT(box.on_m, box.free_space_m) << box.on_m << " vs " << box.free_space_m;
  EXPECT_LT(box.on_volume, box.off_volume - 0.2) << box.on_volume << " vs " << box.off_volume;
  EXPECT_LT(fruit.on_m, fruit.off_m) << fruit.on_m << " vs " << fruit.off_m;
  // The ball's one-view estimate is nearly right already: beside its silhouette, free space 2 cm from the
  // observed points is a few millimetres from the hidden side; told the observed distance the fit cuts into
  // the ball, told the shadow's it stays within a millimetre of the one-view estimate, and so does the
  // completion.
  EXPECT_LT(ball.on_m, ball.off_m + 0.001) << ball.on_m << " vs " << ball.off_m;
  EXPECT_LT(ball.free_space_m, ball.no_shadow_m) << ball.free_space_m << " vs " << ball.no_shadow_m;
}

TEST(SimulatedScene, FreeSpaceAtTheFootKeepsTheHiddenSideFromFlaringAtTheTable) {
  // A sponge-sized box (7.9 × 11.5 × 4.5 cm) lying on a table, one view, no touch. The lowest centimetre is
  // S1's table band: the GPIS gets no object point there, and without free space at the foot the hidden
  // side's estimate flares out beside the table. Measured 5 mm outside the true hidden faces at 1–10 mm
  // height (and 5 mm inside them, which should stay inside), over three scenes.
  const sim::SimObject object =
      sim::ObjectLibrary().Prepare(testing::BoxMesh(Eigen::Vector3d(0.079, 0.115, 0.045)), "sponge-like box");
  const ThreadPool pool(0);
  RunArgs args;
  args.pool = &pool;
  struct Counts {
    int outside = 0, flared = 0, kept = 0;
  };
  const auto measure = [&](int foot_points, std::uint64_t seed, Counts& c) {
    Pipeline::Options o;
    o.segmenter.free_space_foot_points = foot_points;
    const SimulatedPerception p =
        PerceiveSimulatedScene(Pipeline(Armar6(), o), sim::SceneSimulator(), object, seed, {}, args);
    const Eigen::Isometry3d T_WC = p.estimate.scene.T_CW.inverse();
    const Eigen::Vector3d sensor_W = T_WC.translation();
    TriangleMesh truth_W = p.scene.truth_C;
    for (Eigen::Index i = 0; i < truth_W.vertices.cols(); ++i)
      truth_W.vertices.col(i) = (T_WC * truth_W.vertices.col(i).cast<double>()).cast<float>();
    const sim::SurfaceSamples samples = sim::SampleSurface(truth_W, 20000, 7);
    for (Eigen::Index i = 0; i < samples.points.cols(); ++i) {
      const Eigen::Vector3d x = samples.points.col(i), n = samples.normals.col(i);
      if (x.z() < 0.001 || x.z() > 0.01 || std::abs(n.z()) > 0.3 || n.dot(sensor_W - x) > 0.0) continue;
      ++c.outside;
      c.flared += p.estimate.exploration.model->Predict(x + 0.005 * n).mean > 0.0;
      c.kept += p.estimate.exploration.model->Predict(x - 0.005 * n).mean > 0.0;
    }
  };
  Counts with, without;
  for (std::uint64_t seed : {1, 2, 3}) {
    measure(200, seed, with);
    measure(0, seed, without);
  }
  ASSERT_GT(with.outside, 300);
  std::cout << "5 mm outside the hidden faces at the foot, inside the estimate: " << with.flared << " of "
            << with.outside << " with free space at the foot, " << without.flared << " of " << without.outside
            << " without; 5 mm inside, still inside: " << with.kept << " and " << without.kept << "\n";
  // Measured: 212 against 511 of 3327 outside; inside 1751 against 1889 (a one-view estimate's hidden side
  // is short of the truth there either way; the foot takes little more away).
  EXPECT_LT(with.flared, 0.6 * without.flared);
  EXPECT_GT(with.kept, 0.85 * without.kept);
}

TEST(SimulatedScene, TheGroundTruthPutsTheMeshUnderTheObjectPoints) {
  const SimulatedPerception& p = CylinderScene();
  const sim::SimulatedScene& s = p.scene;
  std::vector<Eigen::Index> on_object;
  for (std::size_t i = 0; i < s.frame.mesh_index.size(); ++i) {
    if (s.frame.mesh_index[i] == 0) on_object.push_back(static_cast<Eigen::Index>(i));
  }
  ASSERT_GT(on_object.size(), 500u);
  const Eigen::Matrix3Xd points = s.frame.cloud_C.points(Eigen::all, on_object).cast<double>();
  EXPECT_LT(sim::DistanceToMesh(points, s.truth_C).mean_m, 0.006);  // noise + quantization at ~0.9 m
  // T_C_object maps the prepared (unplaced) mesh the same way.
  const Eigen::Isometry3d T = s.T_C_object();
  const Eigen::Vector3d v0 = T * (s.placed.scale * CylinderObject().mesh.vertices.col(0).cast<double>());
  EXPECT_LT((v0 - s.truth_C.vertices.col(0).cast<double>()).norm(), 1e-5);
  // Contacts lie on the true surface; the table plane passes under the object's lowest point.
  Eigen::Matrix3Xd contacts(3, static_cast<Eigen::Index>(p.contacts_C.size()));
  for (std::size_t i = 0; i < p.contacts_C.size(); ++i)
    contacts.col(static_cast<Eigen::Index>(i)) = p.contacts_C[i].point;
  EXPECT_LT(sim::DistanceToMesh(contacts, s.truth_C).max_m, 1e-4);
  double lowest = 1e9;
  for (Eigen::Index i = 0; i < s.truth_C.vertices.cols(); ++i)
    lowest =
        std::min(lowest, s.table_C.head<3>().dot(s.truth_C.vertices.col(i).cast<double>()) + s.table_C(3));
  EXPECT_NEAR(lowest, 0.0, 2e-3);
}

TEST(SimulatedScene, SameSeedSameSceneBitForBitForAnyThreadCount) {
  const SimulatedPerception& a = CylinderScene(1);
  const SimulatedPerception& b = CylinderScene(2);
  EXPECT_EQ(a.scene.frame.cloud_C.points, b.scene.frame.cloud_C.points);
  ASSERT_EQ(a.contacts_C.size(), b.contacts_C.size());
  for (std::size_t i = 0; i < a.contacts_C.size(); ++i)
    EXPECT_EQ(a.contacts_C[i].point, b.contacts_C[i].point);
  EXPECT_EQ(a.estimate.exploration.mesh.vertices, b.estimate.exploration.mesh.vertices);
  EXPECT_EQ(a.scene.T_C_object().matrix(), b.scene.T_C_object().matrix());
}

TEST(SimulatedScene, RefusesGivenTouchesAndBadOptions) {
  Pipeline::Options o;
  const Pipeline pipeline(Armar6(), o);
  RunArgs args;
  args.contacts_C.push_back(Contact{});
  testing::ExpectThrowWith<InvalidArgument>(
      [&] { PerceiveSimulatedScene(pipeline, sim::SceneSimulator(), CylinderObject(), 1, {}, args); },
      {"starts with no touches"});
  SimulationOptions bad;
  bad.error_samples = -1;
  testing::ExpectThrowWith<InvalidArgument>(
      [&] { PerceiveSimulatedScene(pipeline, sim::SceneSimulator(), CylinderObject(), 1, bad); },
      {"error_samples = -1"});
}

}  // namespace
}  // namespace vhgrasp::pipeline
