// sim::TableScene, sim::DepthCamera, sim::TouchSimulator, exploration::TouchPlanner and sim::SceneSimulator
// (through the pipeline: tests/pipeline/simulation_test.cpp).

#include <gtest/gtest.h>

#include <cmath>

#include "test_meshes.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/sim/depth_camera.hpp"
#include "vhgrasp/sim/object_generator.hpp"
#include "vhgrasp/sim/scene_simulator.hpp"
#include "vhgrasp/sim/surface_error.hpp"
#include "vhgrasp/sim/table_scene.hpp"
#include "vhgrasp/sim/touch_simulator.hpp"

namespace vhgrasp::sim {
namespace {

using testing::BoxMesh;
using testing::ExpectThrowWith;

/// A square facing the camera at depth z, in the optical frame (camera at the origin looking along +z).
TriangleMesh FrontoParallelSquare(double side, double z) {
  TriangleMesh m = TableTopMesh(side, side);
  m.vertices.row(2).setConstant(static_cast<float>(z));
  return m;
}

DepthCamera::Options Exact() {
  DepthCamera::Options o;
  o.noise = DepthNoiseModel::kNone;
  o.quantize = false;
  return o;
}

TEST(DepthCamera, APlaneComesBackAtItsDepthWithinTheNoise) {
  const double z = 1.5;
  const std::vector<TriangleMesh> plane = {FrontoParallelSquare(2.0, z)};
  const DepthFrame exact = DepthCamera(Exact()).Render(plane, Eigen::Isometry3d::Identity(), 1);
  ASSERT_EQ(exact.cloud_C.size(), 640 * 480);  // the square fills the view
  EXPECT_NEAR(exact.cloud_C.points.row(2).minCoeff(), z, 1e-5);
  EXPECT_NEAR(exact.cloud_C.points.row(2).maxCoeff(), z, 1e-5);

  const DepthCamera noisy{DepthCamera::Options{}};
  const DepthFrame frame = noisy.Render(plane, Eigen::Isometry3d::Identity(), 1);
  ASSERT_EQ(frame.cloud_C.size(), 640 * 480);
  const Eigen::ArrayXd d = frame.cloud_C.points.row(2).transpose().cast<double>().array();
  const double mean = d.mean();
  const double sd = std::sqrt((d - mean).square().mean());
  // Nguyen et al. at 1.5 m: σ = 1.2 mm + 1.9 mm · 1.1² = 3.5 mm; disparity steps of z²/(8 f b) = 7.1 mm add
  // a uniform error of step/√12.
  const double sigma = noisy.AxialSigma(z, 0.0);
  EXPECT_NEAR(sigma, 0.0012 + 0.0019 * 1.1 * 1.1, 1e-12);
  const double step = z * z / (8.0 * 525.0 * 0.075);
  const double expected_sd = std::sqrt(sigma * sigma + step * step / 12.0);
  EXPECT_NEAR(mean, z, 0.001);
  EXPECT_NEAR(sd, expected_sd, 0.15 * expected_sd);
  // Quantized depths take only the sensor's disparity levels.
  EXPECT_NEAR(noisy.Quantize(1.0) - noisy.Quantize(1.0 + step / 1.5 / 1.5 / 2.0 - 1e-9), 0.0, 1e-3);
  for (int i = 0; i < 1000; i += 97) {
    const double disparity = 525.0 * 0.075 / d[i] / 0.125;
    EXPECT_NEAR(disparity, std::round(disparity), 1e-3);
  }
}

TEST(DepthCamera, PixelCountsMatchTheAnalyticProjection) {
  const double side = 0.2, z = 1.0;
  const DepthFrame f =
      DepthCamera(Exact()).Render({FrontoParallelSquare(side, z)}, Eigen::Isometry3d::Identity(), 1);
  const double pixels_per_side = side * 525.0 / z;  // 105 px
  EXPECT_NEAR(static_cast<double>(f.cloud_C.size()), pixels_per_side * pixels_per_side,
              4.0 * pixels_per_side);
  // Every hit back-projects into the square.
  EXPECT_LE(f.cloud_C.points.row(0).cwiseAbs().maxCoeff(), side / 2 + 1e-4);
  EXPECT_LE(f.cloud_C.points.row(1).cwiseAbs().maxCoeff(), side / 2 + 1e-4);
  // Nearer than min_range_m: no return at all.
  const DepthFrame near =
      DepthCamera(Exact()).Render({FrontoParallelSquare(side, 0.3)}, Eigen::Isometry3d::Identity(), 1);
  EXPECT_EQ(near.cloud_C.size(), 0);
  EXPECT_GT(near.out_of_range, 0u);
}

TEST(DepthCamera, OfABoxOnlyTheFacesTowardTheCameraAppear) {
  const Eigen::Vector3d half(0.04, 0.06, 0.05);
  const TriangleMesh box = BoxMesh(2 * half);
  const Eigen::Vector3d camera(-0.7, -0.3, 0.6);
  const Eigen::Isometry3d T_WC = LookAt(camera, Eigen::Vector3d::Zero());
  DepthCamera::Options o = Exact();
  o.grazing_dropout_deg = 90.0;
  const DepthFrame f = DepthCamera(o).Render({box}, T_WC, 1);
  ASSERT_GT(f.cloud_C.size(), 1000);
  // Faces: −x, +x, −y, +y, −z, +z. The camera sees −x, −y and +z.
  std::array<int, 6> hits{};
  const Eigen::Matrix3Xd p_W = T_WC * f.cloud_C.points.cast<double>();
  for (Eigen::Index i = 0; i < p_W.cols(); ++i) {
    const Eigen::Vector3d q = p_W.col(i).cwiseQuotient(half);
    Eigen::Index axis;
    q.cwiseAbs().maxCoeff(&axis);
    EXPECT_NEAR(std::abs(q[axis]), 1.0, 1e-3);
    ++hits[2 * axis + (q[axis] > 0 ? 1 : 0)];
  }
  EXPECT_GT(hits[0], 100);
  EXPECT_GT(hits[2], 100);
  EXPECT_GT(hits[5], 100);
  EXPECT_EQ(hits[1] + hits[3] + hits[4], 0);
  // The camera sees each face in proportion to its projected area: −y (12 × 10 cm... seen at 23°) vs +z.
  EXPECT_EQ(f.mesh_index.size(), static_cast<std::size_t>(f.cloud_C.size()));
}

TEST(DepthCamera, GrazingReturnsAreDroppedAndTheFrameIsTheSameForAnyThreadCount) {
  // A plane seen at 85° incidence: nothing with an 80° dropout, everything without.
  TriangleMesh floor = TableTopMesh(20.0, 20.0);
  const Eigen::Isometry3d T_WC = LookAt(Eigen::Vector3d(-3.0, 0, 0.09), Eigen::Vector3d(0, 0, 0.0));
  DepthCamera::Options cut = Exact();
  cut.camera.max_range_m = 30.0;
  const DepthFrame dropped = DepthCamera(cut).Render({floor}, T_WC, 1);
  EXPECT_GT(dropped.dropped_grazing, 0u);
  DepthCamera::Options keep = cut;
  keep.grazing_dropout_deg = 90.0;
  EXPECT_GT(DepthCamera(keep).Render({floor}, T_WC, 1).cloud_C.size(), dropped.cloud_C.size());

  const std::vector<TriangleMesh> scene = {
      BoxMesh(Eigen::Vector3d(0.1, 0.1, 0.1), Eigen::Vector3d(0, 0, 0.05)), TableTopMesh(1.2, 0.8)};
  const Eigen::Isometry3d cam = LookAt(Eigen::Vector3d(-0.8, 0.1, 0.6), Eigen::Vector3d(0, 0, 0.05));
  const ThreadPool pool(2);
  const DepthFrame a = DepthCamera().Render(scene, cam, 42);
  const DepthFrame b = DepthCamera().Render(scene, cam, 42, &pool);
  EXPECT_EQ(a.cloud_C.points, b.cloud_C.points);
  EXPECT_EQ(a.mesh_index, b.mesh_index);
  EXPECT_NE(DepthCamera().Render(scene, cam, 43).cloud_C.points, a.cloud_C.points);
}

TEST(DepthCamera, BadOptionsAndMeshesAreRefused) {
  DepthCamera::Options o;
  o.baseline_m = 0.0;
  ExpectThrowWith<InvalidArgument>([&] { DepthCamera{o}; }, {"baseline_m"});
  TriangleMesh bad = BoxMesh(Eigen::Vector3d(0.1, 0.1, 0.1));
  bad.vertices(0, 0) = std::numeric_limits<float>::infinity();
  ExpectThrowWith<InvalidArgument>([&] { DepthCamera().Render({bad}, Eigen::Isometry3d::Identity(), 1); },
                                   {"mesh 0", "non-finite"});
  EXPECT_EQ(ParseDepthNoiseModel("none"), DepthNoiseModel::kNone);
  ExpectThrowWith<InvalidArgument>([] { ParseDepthNoiseModel("kinect"); }, {"kinect", "nguyen2012"});
}

TEST(TableScene, ABoxComesToRestOnAFace) {
  const Eigen::Vector3d size(0.05, 0.08, 0.12);
  const TriangleMesh box = BoxMesh(size, Eigen::Vector3d(0.01, -0.02, 0.03));  // off-centre on purpose
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const PlacedObject p = TableScene().Place(box, seed);
    SCOPED_TRACE(p.Report());
    EXPECT_TRUE(p.settled);
    const Eigen::Vector3d up = p.T_S_object.linear().transpose() * Eigen::Vector3d::UnitZ();
    Eigen::Index axis;
    up.cwiseAbs().maxCoeff(&axis);
    EXPECT_GT(std::abs(up[axis]), std::cos(1.0 * M_PI / 180.0));  // a face down, within 1°
    EXPECT_NEAR(p.mesh_S.vertices.row(2).minCoeff(), 0.0f, 1e-6f);
    const Eigen::Vector3d centre = p.T_S_object * Eigen::Vector3d(0.01, -0.02, 0.03);
    EXPECT_NEAR(centre.x(), 0.0, 1e-6);
    EXPECT_NEAR(centre.y(), 0.0, 1e-6);
    EXPECT_NEAR(centre.z(), size[axis] / 2, 0.001);
  }
}

TEST(TableScene, SameSeedSamePoseAndScaleInRange) {
  TableScene::Options o;
  o.scale_min = 0.8;
  o.scale_max = 1.2;
  const GeneratedObject bottle = ObjectGenerator().Generate(1, 0, ObjectKind::kBottle);
  const PlacedObject a = TableScene(o).Place(bottle.mesh, 9);
  const PlacedObject b = TableScene(o).Place(bottle.mesh, 9);
  EXPECT_EQ(a.T_S_object.matrix(), b.T_S_object.matrix());
  EXPECT_EQ(a.mesh_S.vertices, b.mesh_S.vertices);
  EXPECT_GE(a.scale, 0.8);
  EXPECT_LE(a.scale, 1.2);
  EXPECT_NE(TableScene(o).Place(bottle.mesh, 10).T_S_object.matrix(), a.T_S_object.matrix());
  o.scale_max = 0.5;
  ExpectThrowWith<InvalidArgument>([&] { TableScene{o}; }, {"scale_max"});
}

TEST(TouchSimulator, ATouchTowardASphereLandsOnIt) {
  ObjectGenerator::Options fine;  // a fine sphere, so that its face normals are the sphere's within 0.1 rad
  fine.resolution_m = 0.0015;
  fine.max_faces = 40000;
  const GeneratedObject g = ObjectGenerator(fine).Generate(2, 0, ObjectKind::kSphere);
  const double r = g.dimensions_m[0].second;
  const Eigen::Vector3d c(0, 0, r);
  const TouchSimulator touch(g.mesh, {});
  const double rf = touch.options().fingertip_radius_m;
  // Straight at the centre from several sides, and along lines passing the centre at an offset b.
  Rng rng(5);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d a = rng.UnitVector();
    Eigen::Vector3d side = a.cross(Eigen::Vector3d::UnitX());
    if (side.norm() < 0.1) side = a.cross(Eigen::Vector3d::UnitY());
    const double b = (i % 4) * 0.25 * r;
    const Eigen::Vector3d line_point = c + b * side.normalized();
    const TouchOutcome o = touch.Touch({line_point - 0.2 * a, a, 0.0});
    ASSERT_EQ(o.result, TouchResult::kTouched) << i;
    // Analytic first contact: the fingertip centre reaches distance r + rf from c.
    const Eigen::Vector3d s = line_point - 0.2 * a - 0.1 * a;  // start point of the probe
    const double along = (c - s).dot(a);
    const double t = along - std::sqrt(std::pow(r + rf, 2) - (s + along * a - c).squaredNorm());
    const Eigen::Vector3d centre = s + t * a;
    const Eigen::Vector3d expected = c + r * (centre - c).normalized();
    EXPECT_LT((o.contact.point - expected).norm(), 0.001) << i;
    EXPECT_NEAR((o.contact.point - c).norm(), r, 0.001);
    ASSERT_TRUE(o.contact.normal.has_value());
    EXPECT_GT(o.contact.normal->dot((expected - c).normalized()), std::cos(0.1));
  }
}

TEST(TouchSimulator, MissesTableAndStartInsideAreReported) {
  const GeneratedObject g = ObjectGenerator().Generate(2, 0, ObjectKind::kSphere);
  const double r = g.dimensions_m[0].second;
  TouchSimulator::Options o;
  o.table_plane = Eigen::Vector4d(0, 0, 1, 0);
  const TouchSimulator touch(g.mesh, o);
  // Beside the sphere: a miss.
  EXPECT_EQ(touch.Touch({Eigen::Vector3d(0, r + 0.02, r), Eigen::Vector3d::UnitX(), 0}).result,
            TouchResult::kMissed);
  // Down beside it: the table stops the fingertip.
  const TouchOutcome down = touch.Touch({Eigen::Vector3d(r + 0.03, 0, 0.0), -Eigen::Vector3d::UnitZ(), 0});
  EXPECT_EQ(down.result, TouchResult::kBlockedByTable);
  EXPECT_NEAR(down.fingertip_centre.z(), o.fingertip_radius_m, 1e-9);
  // A start point inside the sphere (target far beyond it along the approach).
  const TouchOutcome inside = touch.Touch({Eigen::Vector3d(0.1, 0, r), Eigen::Vector3d::UnitX(), 0});
  EXPECT_EQ(inside.result, TouchResult::kStartsInside);
  EXPECT_FALSE(touch.AsFunction()({Eigen::Vector3d(0.1, 0, r), Eigen::Vector3d::UnitX(), 0}).has_value());
}

TEST(ObjectLibrary, AnOpenSheetGetsItsAreaCentroidWithANote) {
  TriangleMesh sheet = TableTopMesh(0.2, 0.1);
  sheet.vertices.row(0).array() += 0.3f;
  // No volume, so the area centroid, with a note.
  const SimObject o = ObjectLibrary().Prepare(sheet, "sheet");
  EXPECT_TRUE(o.centroid_m.isApprox(Eigen::Vector3d(0.3, 0, 0), 1e-6));
  EXPECT_NE(o.Report().find("area centroid"), std::string::npos);
}

TEST(SurfaceError, SamplesLieOnTheMeshAndDistancesAreExact) {
  const TriangleMesh box = BoxMesh(Eigen::Vector3d(0.1, 0.1, 0.1));
  const SurfaceSamples s = SampleSurface(box, 500, 3);
  // (FCL has no point shape: a 10 µm probe sphere stands in, so distances are good to about 10 µm.)
  EXPECT_LT(DistanceToMesh(s.points, box).max_m, 2e-5);
  // Every sample pushed out by 7 mm along its normal is 7 mm away.
  const DistanceStats d = DistanceToMesh(s.points + 0.007 * s.normals, box);
  EXPECT_NEAR(d.mean_m, 0.007, 2e-5);
  EXPECT_NEAR(d.max_m, 0.007, 2e-5);
}

}  // namespace
}  // namespace vhgrasp::sim
