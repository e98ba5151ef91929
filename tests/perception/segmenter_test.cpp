#include "vhgrasp/perception/segmenter.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "perception/small_segments.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/random.hpp"
#include "vhgrasp/core/sampling.hpp"
#include "vhgrasp/io/cloud_io.hpp"
#include "vhgrasp/perception/segmentation_score.hpp"
#include "vhgrasp/sim/object_library.hpp"
#include "vhgrasp/sim/primitive_scene.hpp"
#include "vhgrasp/sim/scene_simulator.hpp"

namespace vhgrasp::perception {
namespace {
using sim::PrimitiveScene;
using testing::ExpectThrowWith;

Eigen::Isometry3d At(double x, double y, double z) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

const Eigen::Vector3d kBoxSize(0.06, 0.08, 0.12);
const Eigen::Vector3d kBoxCentre(0.0, 0.0, 0.06);

/// A 6 × 8 × 12 cm box on a table seen from the front and above; the box's axes are those of W, since W's x
/// is the horizontal direction from the camera to the object.
sim::RenderedScene BoxScene(double noise_m, double outliers, bool wall = false) {
  PrimitiveScene scene;
  scene.AddRectangle(At(0.1, 0.0, 0.0), 1.2, 1.0);
  scene.AddBox(At(kBoxCentre.x(), kBoxCentre.y(), kBoxCentre.z()), kBoxSize);
  if (wall) {  // a wall just behind the table, larger in the image than the table
    Eigen::Isometry3d w = At(0.7, 0.0, 0.5);
    w.linear() = Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
    scene.AddRectangle(w, 3.0, 4.0);
  }
  PrimitiveScene::RenderOptions r;
  r.camera_position_S = Eigen::Vector3d(-0.7, 0.0, 0.55);
  r.look_at_S = Eigen::Vector3d(0.0, 0.0, wall ? 0.2 : 0.05);
  r.depth_noise_m = noise_m;
  r.outlier_fraction = outliers;
  r.seed = 3;
  return scene.Render(r);
}

class NoisyBox : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    rendered_ = new sim::RenderedScene(BoxScene(0.002, 0.05));
    scene_ = new SegmentedScene(Segmenter().Run(rendered_->cloud_C));
  }
  static void TearDownTestSuite() {
    delete scene_;
    delete rendered_;
  }
  static sim::RenderedScene* rendered_;
  static SegmentedScene* scene_;
};
sim::RenderedScene* NoisyBox::rendered_ = nullptr;
SegmentedScene* NoisyBox::scene_ = nullptr;

TEST_F(NoisyBox, TablePlaneIsRecoveredWithin1DegreeAnd2mm) {
  const Eigen::Isometry3d T_CS = rendered_->T_SC.inverse();
  const Eigen::Vector3d n_true = T_CS.linear() * Eigen::Vector3d::UnitZ();
  const double d_true = -n_true.dot(T_CS.translation());
  const Eigen::Vector3d n = scene_->plane_C.head<3>();
  EXPECT_LT(std::acos(std::min(1.0, n.dot(n_true))) * 180 / std::numbers::pi, 1.0);
  EXPECT_NEAR(scene_->plane_C[3], d_true, 0.002);
  // W's z is the table normal and its origin lies on the table.
  EXPECT_TRUE(scene_->T_CW.linear().col(2).isApprox(n, 1e-9));
  EXPECT_NEAR(n.dot(scene_->T_CW.translation()) + scene_->plane_C[3], 0.0, 1e-6);
}

TEST_F(NoisyBox, BoxExtentIsWithin5mm) {
  const Eigen::Vector3d e = scene_->extent_W();
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(e[a], kBoxSize[a], 0.005) << "axis " << a << ": " << e.transpose();
  EXPECT_NEAR(scene_->bbox_min_W.z(), 0.0, 1e-12);
}

TEST_F(NoisyBox, NormalsPointOutward) {
  const Eigen::Isometry3d T_SW = rendered_->T_SC * scene_->T_CW;
  const PointCloud& obj = scene_->object_W;
  ASSERT_GT(obj.size(), 500);
  int good = 0;
  for (Eigen::Index i = 0; i < obj.size(); ++i) {
    const Eigen::Vector3d local = T_SW * obj.points.col(i).cast<double>() - kBoxCentre;
    Eigen::Index face = 0;
    (local.array().abs() / (0.5 * kBoxSize.array())).maxCoeff(&face);
    Eigen::Vector3d n_true = Eigen::Vector3d::Zero();
    n_true[face] = local[face] > 0 ? 1.0 : -1.0;
    good += (T_SW.linear() * obj.normals.col(i).cast<double>()).dot(n_true) > 0.9;
  }
  EXPECT_GE(good, 0.95 * static_cast<double>(obj.size())) << good << " of " << obj.size();
}

TEST_F(NoisyBox, ReductionGivesAbout100PointsCoveringTheObject) {
  const PointCloud& reduced = scene_->reduced_W;
  EXPECT_NEAR(reduced.size(), 100, 10);
  ASSERT_TRUE(reduced.has_normals());
  // Every object point has a reduced point within 2 cm, so no part of the object is left out.
  double worst = 0.0;
  for (Eigen::Index i = 0; i < scene_->object_W.size(); ++i) {
    const double d = (reduced.points.colwise() - scene_->object_W.points.col(i)).colwise().norm().minCoeff();
    worst = std::max(worst, d);
  }
  EXPECT_LT(worst, 0.02);
}

TEST_F(NoisyBox, FreeSpaceLiesOutsideTheBoxAndBoundsItsHiddenSide) {
  const SegmentedScene& s = *scene_;
  ASSERT_GT(s.free_space_W.size(), 100u);
  EXPECT_LE(s.free_space_W.size(), static_cast<std::size_t>(Segmenter::Options().free_space_points));
  // In the render world the box is kBoxSize around kBoxCentre, axis-aligned.
  const Eigen::Isometry3d T_SW = rendered_->T_SC * s.T_CW;
  const auto nearest_observed = [&](const SegmentedScene& scene, const Eigen::Vector3d& q) {
    double nearest = std::numeric_limits<double>::infinity();
    for (Eigen::Index i = 0; i < scene.object_W.size(); ++i)
      nearest = std::min(nearest, (scene.object_W.points.col(i).cast<double>() - q).norm());
    return nearest;
  };
  int behind = 0, under = 0, shortened = 0;
  for (const auto& f : s.free_space_W) {
    const Eigen::Vector3d p = T_SW * f.point;
    const Eigen::Vector3d outside = ((p - kBoxCentre).cwiseAbs() - 0.5 * kBoxSize).cwiseMax(0.0);
    EXPECT_GT(outside.norm(), 0.0) << "free-space point inside the box: " << p.transpose();
    EXPECT_GT(f.distance_m, 0.0);
    if (p.z() < -0.01) {
      ++under;
      EXPECT_NEAR(f.distance_m, 0.02, 1e-9);
    } else {
      // Far enough from the observed points; its distance is to them or to the box's shadow, whichever is
      // nearer, and so never (beyond the shadow samples' 5 mm spacing) more than the true distance to the
      // box.
      const double nearest = nearest_observed(s, f.point);
      EXPECT_GE(nearest, Segmenter::Options().free_space_min_distance_m - 1e-6);
      EXPECT_LE(f.distance_m, std::min(nearest, 0.05) + 1e-5);  // capped at 5 cm
      EXPECT_LE(f.distance_m, outside.norm() + 0.005) << "at " << p.transpose();
      shortened += f.distance_m < nearest - 0.005;
    }
    // The camera is at −x: beyond the box's far face, above the table, is the hidden side's free space.
    if (p.x() > kBoxCentre.x() + 0.5 * kBoxSize.x() && p.z() > 0.0 && p.z() < kBoxSize.z() + 0.03) ++behind;
  }
  EXPECT_GT(shortened, 10) << "points nearer the shadow than the observed points";
  // Without the shadow the distance is to the observed points (which overstates it beside the hidden side).
  Segmenter::Options no_shadow;
  no_shadow.free_space_shadow = false;
  const SegmentedScene plain = Segmenter(no_shadow).Run(rendered_->cloud_C);
  ASSERT_EQ(plain.free_space_W.size(), s.free_space_W.size());
  int overstated = 0;
  for (const auto& f : plain.free_space_W) {
    if (f.point.z() < -0.01) continue;
    EXPECT_NEAR(f.distance_m, std::min(nearest_observed(plain, f.point), 0.05), 1e-5);
    const Eigen::Vector3d outside = ((T_SW * f.point - kBoxCentre).cwiseAbs() - 0.5 * kBoxSize).cwiseMax(0.0);
    overstated += f.distance_m > outside.norm() + 0.005;
  }
  EXPECT_GT(overstated, 0);
  EXPECT_GT(behind, 15);
  EXPECT_GT(under, 3);
  Segmenter::Options off;
  off.free_space_points = 0;
  EXPECT_TRUE(Segmenter(off).Run(rendered_->cloud_C).free_space_W.empty());
}

TEST_F(NoisyBox, FreeSpaceAtTheFootLiesJustAboveTheTableBesideTheBox) {
  // The foot's candidates come last, after the others, which they leave as they were (the default scene has
  // none: off by default).
  Segmenter::Options with_foot;
  with_foot.free_space_foot_points = 200;
  const SegmentedScene s = Segmenter(with_foot).Run(rendered_->cloud_C);
  const auto count = std::find_if(s.counts.begin(), s.counts.end(),
                                  [](const auto& c) { return c.first == "free_space_foot"; });
  ASSERT_NE(count, s.counts.end());
  const std::size_t foot = count->second;
  EXPECT_GT(foot, 30u);
  EXPECT_LE(foot, 200u);
  const SegmentedScene& without = *scene_;
  EXPECT_EQ(Segmenter::Options().free_space_foot_points, 0);
  ASSERT_EQ(without.free_space_W.size() + foot, s.free_space_W.size());
  for (std::size_t i = 0; i < without.free_space_W.size(); ++i)
    EXPECT_EQ(without.free_space_W[i].point, s.free_space_W[i].point);
  const Eigen::Isometry3d T_SW = rendered_->T_SC * s.T_CW;
  int behind = 0;
  for (std::size_t i = without.free_space_W.size(); i < s.free_space_W.size(); ++i) {
    const gpis::FreeSpacePoint& f = s.free_space_W[i];
    // 3, 6 or 9 mm above the table (W's origin lies on it)...
    const double h = f.point.z();
    EXPECT_NEAR(h, 0.003 * std::round(h / 0.003), 1e-6);
    EXPECT_GE(h, 0.003 - 1e-6);
    EXPECT_LE(h, 0.009 + 1e-6);
    // ...outside the box, within 2 cm of it horizontally (up to its points' 2 mm noise, and the ray's slant:
    // 9 mm up a ray rising at ~38° is 12 mm toward the camera), and its distance no more than the true one
    // (up to the shadow's spacing).
    const Eigen::Vector3d p = T_SW * f.point;
    const Eigen::Vector3d outside = ((p - kBoxCentre).cwiseAbs() - 0.5 * kBoxSize).cwiseMax(0.0);
    EXPECT_GT(outside.norm(), 0.0) << p.transpose();
    EXPECT_LT(outside.head<2>().norm(), 0.035) << p.transpose();
    EXPECT_LE(f.distance_m, outside.norm() + 0.005) << p.transpose();
    // The camera is at −x: beside the box's hidden faces is what the foot is for.
    behind += p.x() > kBoxCentre.x() - 0.5 * kBoxSize.x() + 0.01 || std::abs(p.y()) > 0.5 * kBoxSize.y();
  }
  EXPECT_GT(behind, static_cast<int>(foot) / 2);
}

TEST_F(NoisyBox, ObjectInCloudFrameIsTheObjectMovedByTCW) {
  const PointCloud c = scene_->ObjectInCloudFrame();
  ASSERT_EQ(c.size(), scene_->object_W.size());
  const Eigen::Vector3f p = (scene_->T_CW * scene_->object_W.points.col(7).cast<double>()).cast<float>();
  EXPECT_TRUE(c.points.col(7).isApprox(p, 1e-5F));
  EXPECT_TRUE(c.sensor_origin.isZero(1e-5F));  // the camera sits at C's origin
}

TEST(Segmenter, ChoosesTheTableWhenAWallIsLarger) {
  const auto rendered = BoxScene(0.0, 0.0, /*wall=*/true);
  const SegmentedScene s = Segmenter().Run(rendered.cloud_C);
  ASSERT_GE(s.planes.size(), 2u);
  EXPECT_NE(s.chosen_plane, 0);  // the wall is the largest plane
  EXPECT_GT(s.planes[0].inliers, s.planes[static_cast<std::size_t>(s.chosen_plane)].inliers);
  const Eigen::Vector3d up_C = rendered.T_SC.inverse().linear() * Eigen::Vector3d::UnitZ();
  EXPECT_GT(s.plane_C.head<3>().dot(up_C), 0.999);
  EXPECT_NEAR(s.extent_W().z(), kBoxSize.z(), 0.005);
}

TEST(Segmenter, ChoosesTheTableOverTheFloorAndFindsBothObjects) {
  PrimitiveScene::RenderOptions r;
  const auto rendered = PrimitiveScene::TableTop().Render(r);
  const SegmentedScene s = Segmenter().Run(rendered.cloud_C);
  const Eigen::Isometry3d T_CS = rendered.T_SC.inverse();
  EXPECT_NEAR(s.plane_C[3], -(T_CS.linear() * Eigen::Vector3d::UnitZ()).dot(T_CS.translation()), 0.002);
  EXPECT_EQ(s.clusters.size(), 2u);
}

/// Objects standing on the floor seen from 45–60° above (the case of a real Kinect frame): a 12 × 23 × 2.7 cm
/// flat box with a 1.5 cm-thin thing on it, and three 20–25 cm objects beside it. The box's top is a plane
/// nearer the sensor than the floor, with points above it; it must not be taken for the table.
class FlatBoxOnTheFloor : public ::testing::TestWithParam<double> {};

TEST_P(FlatBoxOnTheFloor, TheFloorIsTheTableAndEveryTallObjectIsACluster) {
  struct Tall {
    Eigen::Vector3d centre;
    double height;
  };
  const std::vector<Tall> tall = {
      {{0.05, 0.15, 0.11}, 0.22}, {{0.15, 0.0, 0.125}, 0.25}, {{0.05, -0.25, 0.10}, 0.20}};
  PrimitiveScene scene;
  scene.AddRectangle(At(0.05, 0.0, 0.0), 0.55, 0.8);                         // the floor
  scene.AddBox(At(0.0, -0.05, 0.0135), Eigen::Vector3d(0.12, 0.23, 0.027));  // the flat box
  scene.AddBox(At(0.0, -0.05, 0.0345), Eigen::Vector3d(0.05, 0.06, 0.015));  // a thin thing on it
  scene.AddCylinder(At(tall[0].centre.x(), tall[0].centre.y(), tall[0].centre.z()), 0.035, tall[0].height);
  scene.AddBox(At(tall[1].centre.x(), tall[1].centre.y(), tall[1].centre.z()),
               Eigen::Vector3d(0.07, 0.07, tall[1].height));
  scene.AddCylinder(At(tall[2].centre.x(), tall[2].centre.y(), tall[2].centre.z()), 0.04, tall[2].height);
  PrimitiveScene::RenderOptions r;
  const double elevation = GetParam() * std::numbers::pi / 180.0;
  r.camera_position_S = 0.9 * Eigen::Vector3d(-std::cos(elevation), 0.0, std::sin(elevation));
  r.look_at_S = Eigen::Vector3d(0.05, 0.0, 0.05);
  r.depth_noise_m = 0.001;
  r.seed = 2;
  const auto rendered = scene.Render(r);
  // Both segmentations; LCCP also separates the thin thing from the box it lies on (a concave junction).
  for (const Segmentation segmentation : {Segmentation::kEuclidean, Segmentation::kLccp}) {
    SCOPED_TRACE(std::string(ToString(segmentation)));
    Segmenter::Options o;
    o.segmentation = segmentation;
    const SegmentedScene s = Segmenter(o).Run(rendered.cloud_C);

    // The box's top was found as a plane nearer the sensor (else this scene tests nothing) and rejected.
    const auto top = std::find_if(s.planes.begin(), s.planes.end(),
                                  [&](const PlaneCandidate& p) { return p.rests_on >= 0; });
    ASSERT_NE(top, s.planes.end()) << "the box's top was not found as a plane";
    EXPECT_EQ(top->rests_on, s.chosen_plane);
    EXPECT_LT(top->sensor_height_m, s.planes[static_cast<std::size_t>(s.chosen_plane)].sensor_height_m);
    const bool noted = std::any_of(s.notes.begin(), s.notes.end(), [](const std::string& n) {
      return n.find("is the top of an object on plane") != std::string::npos;
    });
    EXPECT_TRUE(noted);
    // The floor: z = 0 of the world.
    const Eigen::Isometry3d T_CS = rendered.T_SC.inverse();
    EXPECT_GT(s.plane_C.head<3>().dot(T_CS.linear() * Eigen::Vector3d::UnitZ()), 0.999);
    EXPECT_NEAR(s.plane_C[3], -(T_CS.linear() * Eigen::Vector3d::UnitZ()).dot(T_CS.translation()), 0.003);
    // Every tall object is a cluster of its own: centroid within 3 cm (horizontally) and height within 2 cm.
    for (const Tall& t : tall) {
      int found = 0;
      for (const ClusterInfo& c : s.clusters) {
        const Eigen::Vector3d centre = rendered.T_SC * (s.T_CW * c.centroid_W);
        if ((centre - t.centre).head<2>().norm() < 0.03 && std::abs(c.extent_W.z() - t.height) < 0.02)
          ++found;
      }
      EXPECT_EQ(found, 1) << "object at " << t.centre.transpose();
    }
    // and the flat box with its thin thing, one cluster or two.
    EXPECT_EQ(s.clusters.size(), segmentation == Segmentation::kEuclidean ? 4u : 5u);
  }
}

INSTANTIATE_TEST_SUITE_P(CameraElevationDeg, FlatBoxOnTheFloor, ::testing::Values(45.0, 60.0));

TEST(Segmenter, PartsOfABoxOnEitherSideOfAnOccluderAreOneClusterAndASeenGapIsNot) {
  // A long low box (30 × 8 × 7 cm) behind a tall cylinder that hides its middle from a camera 20° above the
  // table: the box is seen in two parts. Beside it, two boxes of one height with a gap the camera sees the
  // table through: they stay two objects.
  PrimitiveScene scene;
  scene.AddRectangle(At(0.1, 0.1, 0.0), 0.6, 1.0);
  scene.AddBox(At(0.16, 0.0, 0.035), Eigen::Vector3d(0.08, 0.30, 0.07));  // the occluded box
  scene.AddCylinder(At(0.0, 0.0, 0.125), 0.04, 0.25);                     // the occluder
  scene.AddBox(At(0.1, 0.27, 0.035), Eigen::Vector3d(0.06, 0.1, 0.07));   // two boxes, a seen gap
  scene.AddBox(At(0.1, 0.43, 0.035), Eigen::Vector3d(0.06, 0.1, 0.07));
  PrimitiveScene::RenderOptions r;
  const double elevation = 20.0 * std::numbers::pi / 180.0;
  r.camera_position_S =
      Eigen::Vector3d(0.1, 0.0, 0.0) + 0.9 * Eigen::Vector3d(-std::cos(elevation), 0.0, std::sin(elevation));
  r.look_at_S = Eigen::Vector3d(0.1, 0.12, 0.05);
  r.depth_noise_m = 0.001;
  r.seed = 3;
  const auto rendered = scene.Render(r);
  const auto boxes_at = [&](const SegmentedScene& s, double y, double length) {
    int found = 0;
    for (const ClusterInfo& c : s.clusters) {
      const Eigen::Vector3d centre = rendered.T_SC * (s.T_CW * c.centroid_W);
      const Eigen::Vector3d extent = (rendered.T_SC.linear() * s.T_CW.linear() * c.extent_W).cwiseAbs();
      if (std::abs(centre.y() - y) < 0.03 && std::abs(extent.y() - length) < 0.03) ++found;
    }
    return found;
  };
  for (const Segmentation segmentation : {Segmentation::kEuclidean, Segmentation::kLccp}) {
    SCOPED_TRACE(std::string(ToString(segmentation)));
    Segmenter::Options o;
    o.segmentation = segmentation;
    o.merge_occluded = false;
    const SegmentedScene apart = Segmenter(o).Run(rendered.cloud_C);
    // Without the step the occluded box is two clusters (else this scene tests nothing).
    EXPECT_EQ(boxes_at(apart, 0.0, 0.30), 0);
    o.merge_occluded = true;
    const SegmentedScene s = Segmenter(o).Run(rendered.cloud_C);
    EXPECT_EQ(boxes_at(s, 0.0, 0.30), 1);
    EXPECT_EQ(s.clusters.size() + 1, apart.clusters.size());
    EXPECT_EQ(boxes_at(s, 0.27, 0.1), 1);
    EXPECT_EQ(boxes_at(s, 0.43, 0.1), 1);
    const bool noted = std::any_of(s.notes.begin(), s.notes.end(), [](const std::string& n) {
      return n.find("occlusion_merge") != std::string::npos;
    });
    EXPECT_TRUE(noted);
  }
}

TEST(Segmenter, APartHangingBetweenTwoOthersJoinsThemAndAStackedBoxKeepsItsCluster) {
  // A drill-like tool lying on its side: a barrel (a 3.4 cm-radius cylinder along x) and a battery (a box as
  // thick) on the table, joined by a grip (a 2 cm-radius cylinder along y) whose lowest point is 1.4 cm
  // above it. LCCP cuts the concave junctions; the grip rests on nothing, so the three are one object.
  // Beside it a 6 cm box stacked on a 10 cm one: two objects, the top box's bottom on the lower one.
  PrimitiveScene scene;
  scene.AddRectangle(At(0.0, 0.0, 0.0), 0.6, 0.9);
  Eigen::Isometry3d barrel = At(0.0, -0.2, 0.034);
  barrel.linear() = Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  scene.AddCylinder(barrel, 0.034, 0.16);
  Eigen::Isometry3d grip = At(0.0, -0.116, 0.034);
  grip.linear() = Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  scene.AddCylinder(grip, 0.02, 0.12);
  scene.AddBox(At(0.0, -0.03, 0.034), Eigen::Vector3d(0.08, 0.07, 0.068));  // the battery
  scene.AddBox(At(0.0, 0.2, 0.05), Eigen::Vector3d(0.12, 0.12, 0.10));      // the lower box
  scene.AddBox(At(0.0, 0.2, 0.13), Eigen::Vector3d(0.07, 0.07, 0.06));      // stacked on it
  PrimitiveScene::RenderOptions r;
  const double elevation = 45.0 * std::numbers::pi / 180.0;
  r.camera_position_S = 0.85 * Eigen::Vector3d(-std::cos(elevation), 0.0, std::sin(elevation));
  r.look_at_S = Eigen::Vector3d(0.0, 0.0, 0.05);
  r.depth_noise_m = 0.001;
  r.seed = 5;
  const auto rendered = scene.Render(r);
  // Clusters whose centre lies within 4 cm of (x, y) and whose height (W's z is up) within 1.5 cm of
  // height_m (the points above the table start 1 cm above it).
  const auto clusters_at = [&](const SegmentedScene& s, double x, double y, double height_m) {
    int found = 0;
    for (const ClusterInfo& c : s.clusters) {
      const Eigen::Vector3d centre = rendered.T_SC * (s.T_CW * c.centroid_W);
      if ((centre - Eigen::Vector3d(x, y, 0)).head<2>().norm() < 0.04 &&
          std::abs(c.extent_W.z() - height_m) < 0.015)
        ++found;
    }
    return found;
  };
  Segmenter::Options o;
  o.merge_hanging = false;
  const SegmentedScene apart = Segmenter(o).Run(rendered.cloud_C);
  ASSERT_GE(apart.clusters.size(), 4u) << "LCCP did not cut the tool (the scene tests nothing)";
  EXPECT_EQ(clusters_at(apart, 0.0, -0.116, 0.058), 0);
  o.merge_hanging = true;
  const SegmentedScene s = Segmenter(o).Run(rendered.cloud_C);
  EXPECT_EQ(s.clusters.size(), 3u);
  // The tool: one cluster from the barrel's back to the battery's front, 24 cm, its centre near the grip's.
  EXPECT_EQ(clusters_at(s, 0.0, -0.116, 0.058), 1);
  EXPECT_NEAR(s.clusters[static_cast<std::size_t>(s.chosen_cluster)].extent_W.norm(),
              Eigen::Vector3d(0.24, 0.16, 0.068).norm(), 0.04);
  EXPECT_EQ(clusters_at(s, 0.0, 0.2, 0.09), 1);  // the lower box
  EXPECT_EQ(clusters_at(s, 0.0, 0.2, 0.06), 1);  // the stacked one
  const bool noted = std::any_of(s.notes.begin(), s.notes.end(), [](const std::string& n) {
    return n.find("hanging_merge") != std::string::npos;
  });
  EXPECT_TRUE(noted);
  // Euclidean clustering has one cluster per connected part already: the step changes nothing there.
  o.segmentation = Segmentation::kEuclidean;
  const SegmentedScene euclidean = Segmenter(o).Run(rendered.cloud_C);
  EXPECT_EQ(clusters_at(euclidean, 0.0, -0.116, 0.058), 1);
}

TEST(Segmenter, AGripReachingBehindABarrelJoinsItAndABoxBehindItDoesNot) {
  // A drill standing on its barrel's back (a 3 cm-radius cylinder, 16 cm tall), its grip (a 2 cm-radius
  // cylinder 5 cm above the table) leaving the barrel's back at 40° from the line of sight and ending in the
  // battery, which rests on the table 14 cm behind the barrel. The camera, 45° above, sees the grip beside
  // and behind the barrel, its junction hidden by it: LCCP and Euclidean clustering both see two objects.
  // The grip is in the air above table the camera saw. On the other side, 4 cm behind the barrel, a box of
  // the battery's height: an object of its own.
  PrimitiveScene scene;
  scene.AddRectangle(At(0.05, 0.0, 0.0), 0.7, 0.8);
  scene.AddCylinder(At(0.0, 0.0, 0.08), 0.03, 0.16);  // the barrel, its axis W's z
  const double heading = 20.0 * std::numbers::pi / 180.0;
  const Eigen::Vector3d along(std::cos(heading), std::sin(heading), 0.0);
  Eigen::Isometry3d grip = At(0.0, 0.0, 0.0);
  grip.linear() = (Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitY()))
                      .toRotationMatrix();
  grip.translation() = 0.08 * along + Eigen::Vector3d(0, 0, 0.05);  // from the barrel's axis to 16 cm out
  scene.AddCylinder(grip, 0.02, 0.16);
  Eigen::Isometry3d battery = At(0.0, 0.0, 0.0);
  battery.linear() = Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  battery.translation() = 0.175 * along + Eigen::Vector3d(0, 0, 0.045);
  scene.AddBox(battery, Eigen::Vector3d(0.04, 0.065, 0.09));
  scene.AddBox(At(0.08, -0.07, 0.03), Eigen::Vector3d(0.05, 0.05, 0.06));  // the box behind
  PrimitiveScene::RenderOptions r;
  const double elevation = 45.0 * std::numbers::pi / 180.0;
  r.camera_position_S = 0.8 * Eigen::Vector3d(-std::cos(elevation), 0.0, std::sin(elevation));
  r.look_at_S = Eigen::Vector3d(0.05, 0.0, 0.06);
  r.depth_noise_m = 0.001;
  r.seed = 7;
  const auto rendered = scene.Render(r);
  // The cluster whose points come nearest (x, y) in S, if any comes within 3 cm; −1 otherwise.
  const auto cluster_at = [&](const SegmentedScene& s, const Eigen::Vector3d& at) {
    std::map<int, double> nearest;
    for (Eigen::Index i = 0; i < rendered.cloud_C.size(); ++i) {
      const int l = s.cluster_of_point[static_cast<std::size_t>(i)];
      if (l < 0) continue;
      const Eigen::Vector3d p = rendered.T_SC * rendered.cloud_C.points.col(i).cast<double>();
      const double d = (p - at).head<2>().norm();
      if (!nearest.count(l) || d < nearest[l]) nearest[l] = d;
    }
    int best = -1;
    for (const auto& [l, d] : nearest) {
      if (d < 0.03 && (best < 0 || d < nearest[best])) best = l;
    }
    return best;
  };
  const Eigen::Vector3d barrel_at(0.0, 0.0, 0.0), battery_at = 0.175 * along, box_at(0.08, -0.07, 0.0);
  for (const Segmentation segmentation : {Segmentation::kLccp, Segmentation::kEuclidean}) {
    SCOPED_TRACE(std::string(ToString(segmentation)));
    Segmenter::Options o;
    o.segmentation = segmentation;
    o.label_points = true;
    o.merge_overhang = false;
    const SegmentedScene apart = Segmenter(o).Run(rendered.cloud_C);
    ASSERT_GE(cluster_at(apart, barrel_at), 0);
    ASSERT_GE(cluster_at(apart, battery_at), 0);
    ASSERT_NE(cluster_at(apart, barrel_at), cluster_at(apart, battery_at))
        << "the barrel and the battery are one cluster already (the scene tests nothing)";
    o.merge_overhang = true;
    const SegmentedScene s = Segmenter(o).Run(rendered.cloud_C);
    EXPECT_GE(cluster_at(s, barrel_at), 0);
    EXPECT_EQ(cluster_at(s, barrel_at), cluster_at(s, battery_at));
    EXPECT_GE(cluster_at(s, box_at), 0);
    EXPECT_NE(cluster_at(s, box_at), cluster_at(s, barrel_at));
    EXPECT_TRUE(std::any_of(s.notes.begin(), s.notes.end(), [](const std::string& n) {
      return n.find("overhang_merge") != std::string::npos;
    }));
  }
}

TEST(Segmenter, SupportFractionIsValidated) {
  Segmenter::Options o;
  o.support_fraction = 0.0;
  ExpectThrowWith<InvalidArgument>([&] { Segmenter{o}; }, {"support_fraction = 0", "(0, 1]"});
  o = {};
  o.up_C = Eigen::Vector3d(std::nan(""), 0.0, 0.0);
  ExpectThrowWith<InvalidArgument>([&] { Segmenter{o}; }, {"up_C", "must be finite"});
  o = {};
  o.occlusion_max_gap_m = 0.0;
  ExpectThrowWith<InvalidArgument>([&] { Segmenter{o}; }, {"occlusion_max_gap_m = 0", "(0, 2]"});
  o = {};
  o.occlusion_rest_height_m = -0.01;
  ExpectThrowWith<InvalidArgument>([&] { Segmenter{o}; }, {"occlusion_rest_height_m = -0.01", "[0, 0.5]"});
}

TEST(Segmenter, FreeSpaceAtTheFootIsValidated) {
  for (const auto& [foot, says] : std::vector<std::pair<int, std::string>>{
           {4001, "free_space_foot_points = 4001"}, {-1, "free_space_foot_points = -1"}}) {
    Segmenter::Options o;
    o.free_space_foot_points = foot;  // 4001: with the default 1000 over the GPIS's 5000
    ExpectThrowWith<InvalidArgument>([&] { Segmenter{o}; },
                                     {says, "free_space_points = 1000", "≥ 0 with a sum ≤ 5000"});
  }
}

TEST(Segmenter, NearestChoiceAndClusterIndexPickTheOtherObject) {
  PrimitiveScene::RenderOptions r;
  const auto rendered = PrimitiveScene::TableTop().Render(r);
  Segmenter::Options o;
  o.cluster_choice = ClusterChoice::kNearest;
  // The cylinder stands at world (0.02, 0.12, 0.055).
  o.nearest_to_C = rendered.T_SC.inverse() * Eigen::Vector3d(0.02, 0.12, 0.11);
  const SegmentedScene s = Segmenter(o).Run(rendered.cloud_C);
  const Eigen::Vector3d centre_world =
      rendered.T_SC * s.T_CW * s.clusters[static_cast<std::size_t>(s.chosen_cluster)].centroid_W;
  EXPECT_NEAR(centre_world.y(), 0.12, 0.03);
  o.cluster_index = 5;
  ExpectThrowWith<InvalidArgument>([&] { Segmenter(o).Run(rendered.cloud_C); },
                                   {"cluster_index = 5", "only 2 clusters"});
}

TEST(Segmenter, CropBoxKeepsOnlyWhatIsInside) {
  PrimitiveScene::RenderOptions r;
  const auto rendered = PrimitiveScene::TableTop().Render(r);
  // Keep world y < 0.03 (the box's side of the table, not the cylinder's), expressed as a box in C.
  const Eigen::Isometry3d T_CS = rendered.T_SC.inverse();
  Eigen::AlignedBox3d crop_C;
  for (double x : {-0.6, 1.0}) {
    for (double y : {-0.6, 0.03}) {
      for (double z : {-0.1, 0.5}) crop_C.extend(T_CS * Eigen::Vector3d(x, y, z));
    }
  }
  // The box in C is axis-aligned there, so it also takes some points beyond y = 0.03 in the world; the
  // cylinder (y from 0.085 to 0.155) stays outside it only if the camera looks along world x, as it does
  // here.
  Segmenter::Options o;
  o.crop_box_C = crop_C;
  const SegmentedScene s = Segmenter(o).Run(rendered.cloud_C);
  EXPECT_EQ(s.clusters.size(), 1u);
  EXPECT_LT(s.counts[2].second, s.counts[1].second);  // "cropped" < "finite"
  EXPECT_EQ(s.counts[2].first, "cropped");
}

TEST(Segmenter, IsDeterministic) {
  const auto rendered = BoxScene(0.002, 0.05);
  const SegmentedScene a = Segmenter().Run(rendered.cloud_C);
  const SegmentedScene b = Segmenter().Run(rendered.cloud_C);
  EXPECT_EQ(a.object_W.points, b.object_W.points);
  EXPECT_EQ(a.reduced_W.normals, b.reduced_W.normals);
}

TEST(MergeSmallSegments, SmallSegmentsJoinTheirLargestNeighbourWhateverLccpNamedThem) {
  // Supervoxels 1-5 | 6 | 7 8 | 9 10 | 11 (alone), in a chain 5-6, 6-7, 8-9; segment labels as LCCP might
  // number them in any order.
  const std::multimap<std::uint32_t, std::uint32_t> adjacency = {{1, 2}, {2, 3}, {3, 4}, {4, 5}, {5, 6},
                                                                 {6, 7}, {7, 8}, {8, 9}, {9, 10}};
  const std::vector<std::uint32_t> members = {1, 1, 1, 1, 1, 2, 3, 3, 4, 4, 5};  // segment of sv 1..11
  for (const std::vector<std::uint32_t>& names :
       {std::vector<std::uint32_t>{7, 3, 9, 1, 4}, std::vector<std::uint32_t>{1, 2, 3, 4, 5},
        std::vector<std::uint32_t>{50, 40, 30, 20, 10}}) {
    std::map<std::uint32_t, std::uint32_t> segment_of;
    for (std::uint32_t sv = 1; sv <= 11; ++sv) segment_of[sv] = names[members[sv - 1] - 1];
    detail::MergeSmallSegments(segment_of, adjacency, 3);
    // Pass 1, by name (smallest supervoxel): 6 joins 1 (5 supervoxels, against 7's 2); 7's neighbours are 6
    // (gone) and 9 (as large as it): it joins 9; 9 grew, so it waits; 11 has no neighbour. Pass 2: 1 has 6,
    // 9 has 4 supervoxels: nothing small with a neighbour is left.
    const std::map<std::uint32_t, std::uint32_t> expected = {{1, 1}, {2, 1}, {3, 1}, {4, 1},  {5, 1},  {6, 1},
                                                             {7, 9}, {8, 9}, {9, 9}, {10, 9}, {11, 11}};
    EXPECT_EQ(segment_of, expected) << "LCCP's names " << names[0] << " " << names[1] << " ...";
  }
  // A tie: a single supervoxel between two segments of 2 joins the one of the smaller name.
  std::map<std::uint32_t, std::uint32_t> tie = {{1, 8}, {2, 8}, {3, 5}, {4, 6}, {5, 6}};
  detail::MergeSmallSegments(tie, {{1, 2}, {2, 3}, {3, 4}, {4, 5}}, 1);
  EXPECT_EQ(tie, (std::map<std::uint32_t, std::uint32_t>{{1, 1}, {2, 1}, {3, 1}, {4, 4}, {5, 4}}));
}

TEST(Segmenter, LccpClustersDoNotDependOnWhereTheHeapPlacesThings) {
  // PCL's LCCP keeps its supervoxel graph in pointer-ordered sets (boost::setS) and its own small-segment
  // filter walked them in that order: on this vhgrasp-sim scene of the validation screwdriver (seed 2) the
  // object came out as 358, 311 or 299 + 59 points depending on what the process had allocated before — a
  // longer argv[0], a second thread, a malloc tunable. The heap is shuffled between runs here by blocks of
  // varied sizes freed in varied patterns.
  const auto dir = testing::SharedData();
  if (dir.empty()) GTEST_SKIP() << "../shared/data not present: the screwdriver scene is made from its scan";
  const sim::SimObject object = sim::ObjectLibrary().Load(dir / "objects" / "043_phillips_screwdriver.obj");
  sim::SceneSimulator::Options so;
  so.camera.noise = sim::ParseDepthNoiseModel("nguyen2012");  // vhgrasp-sim's default
  const PointCloud cloud = sim::SceneSimulator(so).Run(object, 2, nullptr).frame.cloud_C;
  const auto clusters_of = [&](const SegmentedScene& s) {
    std::vector<std::pair<std::size_t, Eigen::Vector3d>> c;
    for (const ClusterInfo& k : s.clusters) c.emplace_back(k.points, k.centroid_W);
    return c;
  };
  const SegmentedScene reference = Segmenter().Run(cloud);
  for (int pattern = 1; pattern <= 6; ++pattern) {
    std::vector<std::unique_ptr<char[]>> blocks;
    for (int i = 0; i < 400 * pattern; ++i) {
      blocks.emplace_back(new char[static_cast<std::size_t>(16 + (i * 37 * pattern) % 240)]);
    }
    for (std::size_t i = 0; i < blocks.size(); ++i) {
      if ((i * 7 + static_cast<std::size_t>(pattern)) % (2 + pattern % 3) == 0) blocks[i].reset();
    }
    const SegmentedScene s = Segmenter().Run(cloud);
    EXPECT_EQ(clusters_of(s), clusters_of(reference)) << "heap pattern " << pattern;
    EXPECT_EQ(s.object_W.points, reference.object_W.points) << "heap pattern " << pattern;
  }
}

TEST(Segmenter, EmptyTableSaysNothingIsOnIt) {
  PrimitiveScene scene;
  scene.AddRectangle(At(0.1, 0.0, 0.0), 1.2, 1.0);
  PrimitiveScene::RenderOptions r;
  r.camera_position_S = Eigen::Vector3d(-0.7, 0.0, 0.55);
  const auto rendered = scene.Render(r);
  ExpectThrowWith<NotFoundError>([&] { Segmenter().Run(rendered.cloud_C); }, {"S1", "nothing on the table"});
}

TEST(Segmenter, SmallScatteredObjectsFormNoCluster) {
  PrimitiveScene scene;
  scene.AddRectangle(At(0.1, 0.0, 0.0), 1.2, 1.0);
  for (int i = 0; i < 8; ++i)
    scene.AddBox(At(-0.2 + 0.06 * i, 0.1 * (i % 2), 0.01), Eigen::Vector3d(0.02, 0.02, 0.02));
  PrimitiveScene::RenderOptions r;
  r.camera_position_S = Eigen::Vector3d(-0.7, 0.0, 0.55);
  const auto rendered = scene.Render(r);
  Segmenter::Options o;
  o.plane_distance_m = 0.005;
  ExpectThrowWith<NotFoundError>([&] { Segmenter(o).Run(rendered.cloud_C); },
                                 {"no object", "form no cluster of at least 50 points"});
}

TEST(Segmenter, CloudWithoutPlaneSaysRansacFoundNone) {
  PointCloud cloud;
  cloud.points = Eigen::Matrix3Xf::Random(3, 20000);  // uniform in a 2 m cube
  cloud.points.row(2).array() += 2.0F;
  ExpectThrowWith<NotFoundError>([&] { Segmenter().Run(cloud); }, {"S1", "RANSAC found no plane"});
}

TEST(Segmenter, TiltedCameraNeedsTheRightUp) {
  const auto rendered = BoxScene(0.0, 0.0);
  Segmenter::Options o;
  o.up_C = Eigen::Vector3d(1, 0, 0);  // sideways: the table is 90° off
  ExpectThrowWith<NotFoundError>([&] { Segmenter(o).Run(rendered.cloud_C); },
                                 {"no table", "max_tilt_deg = 60"});
}

TEST(Segmenter, OptionsAreValidatedWithFieldValueAndRule) {
  Segmenter::Options o;
  o.voxel_leaf_m = -0.1;
  ExpectThrowWith<InvalidArgument>([&] { Segmenter{o}; },
                                   {"Segmenter::Options::voxel_leaf_m = -0.1", "must be > 0"});
  o = {};
  o.min_plane_fraction = 2;
  ExpectThrowWith<InvalidArgument>([&] { Segmenter{o}; }, {"min_plane_fraction", "(0, 1]"});
  o = {};
  o.overhang_min_points = 0;
  ExpectThrowWith<InvalidArgument>([&] { Segmenter{o}; }, {"overhang_min_points = 0", "at least 1"});
  o = {};
  o.overhang_height_m = -0.01;
  ExpectThrowWith<InvalidArgument>([&] { Segmenter{o}; }, {"overhang_height_m = -0.01", "[0, 0.5]"});
  ExpectThrowWith<InvalidArgument>([] { Segmenter().Run(PointCloud{}); }, {"empty"});
}

TEST(FarthestPointSample, SpreadsOverALineEvenly) {
  Eigen::Matrix3Xf line = Eigen::Matrix3Xf::Zero(3, 101);
  for (int i = 0; i <= 100; ++i) line(0, i) = static_cast<float>(i);
  const auto idx = FarthestPointSample(line, 3);
  ASSERT_EQ(idx.size(), 3u);
  std::vector<int> sorted = idx;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(sorted, (std::vector<int>{0, 50, 100}));
  EXPECT_EQ(FarthestPointSample(line, 500).size(), 101u);
}

TEST(ScoreSegmentation, CountsRecallSplitsAndMergesOnKnownLabels) {
  // Labels (group 10): 0–9 background, 20–29 object 2, 30–39 object 3, 40 object 4 (too small to score).
  std::vector<std::uint32_t> labels;
  std::vector<int> clusters;
  const auto add = [&](std::uint32_t label, int cluster, int n) {
    labels.insert(labels.end(), static_cast<std::size_t>(n), label);
    clusters.insert(clusters.end(), static_cast<std::size_t>(n), cluster);
  };
  add(1, -1, 500);   // table, no cluster
  add(21, 0, 800);   // object 2: 800 of its 1000 points in cluster 0 (two part labels, one object) ...
  add(25, -1, 200);  // ... 200 in none
  add(3, 0, 100);    // table points in cluster 0: IoU(2, 0) = 800 / (1000 + 900 − 800) = 0.727
  add(30, 1, 600);   // object 3 split: 600 in cluster 1, 400 in cluster 2
  add(31, 2, 400);
  add(40, 2, 50);  // object 4: too few points to be scored, but merged into cluster 2 with object 3
  SegmentationScoreOptions o;
  o.min_points = 100;
  const SegmentationScore score = ScoreSegmentation(labels, clusters, o);
  ASSERT_EQ(score.objects.size(), 2u);
  EXPECT_EQ(score.objects[0].object, 2u);
  EXPECT_EQ(score.objects[0].points, 1000u);
  EXPECT_EQ(score.objects[0].best_cluster, 0);
  EXPECT_NEAR(score.objects[0].iou, 800.0 / 1100.0, 1e-12);
  EXPECT_TRUE(score.objects[0].recalled);
  EXPECT_FALSE(score.objects[0].split);
  EXPECT_EQ(score.objects[1].best_cluster, 1);
  EXPECT_NEAR(score.objects[1].iou, 0.6, 1e-12);  // 600 / (1000 + 600 − 600)
  EXPECT_TRUE(score.objects[1].split);            // 60 % and 40 %, both ≥ 25 %
  EXPECT_EQ(score.Recalled(), 2u);
  EXPECT_EQ(score.Split(), 1u);
  EXPECT_EQ(score.Merged(), 0u);  // object 4 is not scored, so cluster 2 merges nothing scored
  // One cluster for both objects: each is merged, and neither is recalled at IoU 0.5 (1000 / 2100).
  std::fill(clusters.begin(), clusters.end(), 5);
  const SegmentationScore one = ScoreSegmentation(labels, clusters, o);
  EXPECT_EQ(one.Merged(), 2u);
  EXPECT_EQ(one.Recalled(), 0u);
  ExpectThrowWith<InvalidArgument>([&] { ScoreSegmentation(labels, std::vector<int>(3, 0), o); },
                                   {"labels but 3 cluster indices"});
}

TEST(Segmenter, LabelPointsGivesEveryClusteredPointItsCluster) {
  PrimitiveScene::RenderOptions r;
  const auto rendered = PrimitiveScene::TableTop().Render(r);
  Segmenter::Options o;
  o.label_points = true;
  const SegmentedScene s = Segmenter(o).Run(rendered.cloud_C);
  ASSERT_EQ(s.cluster_of_point.size(), static_cast<std::size_t>(rendered.cloud_C.size()));
  // Every point of a cluster is above the table and near that cluster's centroid (the objects are < 15 cm).
  std::vector<std::size_t> members(s.clusters.size(), 0);
  for (std::size_t i = 0; i < s.cluster_of_point.size(); ++i) {
    const int c = s.cluster_of_point[i];
    if (c < 0) continue;
    ASSERT_LT(c, static_cast<int>(s.clusters.size()));
    ++members[static_cast<std::size_t>(c)];
    const Eigen::Vector3d p_W =
        s.T_CW.inverse() * rendered.cloud_C.points.col(static_cast<Eigen::Index>(i)).cast<double>();
    EXPECT_GT(p_W.z(), 0.009);
    EXPECT_LT((p_W - s.clusters[static_cast<std::size_t>(c)].centroid_W).norm(), 0.15);
  }
  // At full resolution a cluster has more points than downsampled, and the chosen one at least those
  // gathered.
  for (std::size_t c = 0; c < s.clusters.size(); ++c) EXPECT_GT(members[c], s.clusters[c].points);
  EXPECT_TRUE(Segmenter().Run(rendered.cloud_C).cluster_of_point.empty());
}

/// Real table-top captures beside the checkout: a plane and one object of plausible size.
class RealScenes : public ::testing::TestWithParam<const char*> {};

TEST_P(RealScenes, FindATableAndAnObjectOfPlausibleSize) {
  const auto dir = testing::SharedData();
  if (dir.empty()) GTEST_SKIP() << "../shared/data not present: real-scene test skipped";
  const auto input = io::ReadCloud(dir / "scenes" / GetParam());
  const SegmentedScene s = Segmenter().Run(input.cloud);
  EXPECT_LT(s.planes[static_cast<std::size_t>(s.chosen_plane)].tilt_deg, 60.0);
  EXPECT_GT(s.object_W.size(), 500);
  EXPECT_EQ(s.reduced_W.size(), 100);
  const Eigen::Vector3d e = s.extent_W();
  EXPECT_TRUE((e.array() > 0.02).all() && (e.array() < 0.7).all()) << e.transpose();
}

INSTANTIATE_TEST_SUITE_P(SharedData, RealScenes,
                         ::testing::Values("mosd_test45.pcd",
                                           "pcl_grabber_frame_20121214T142255.814212.pcd"));

}  // namespace
}  // namespace vhgrasp::perception
