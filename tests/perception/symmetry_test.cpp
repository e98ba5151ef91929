#include "vhgrasp/perception/symmetry.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/gpis/gpis.hpp"
#include "vhgrasp/perception/segmenter.hpp"
#include "vhgrasp/sim/primitive_scene.hpp"

namespace vhgrasp::perception {
namespace {
using sim::PrimitiveScene;

Eigen::Isometry3d Pose(double x, double y, double z, double yaw_deg = 0.0) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() =
      Eigen::AngleAxisd(yaw_deg * std::numbers::pi / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

/// A scene of boxes on a table seen from the front and above (camera at −x, 55 cm up), segmented.
struct Seen {
  sim::RenderedScene rendered;
  SegmentedScene scene;
  /// W in the render frame S.
  Eigen::Isometry3d T_SW() const { return rendered.T_SC * scene.T_CW; }
};

Seen SeeBoxes(const std::vector<std::pair<Eigen::Isometry3d, Eigen::Vector3d>>& boxes,
              const Segmenter::Options& options = {}) {
  PrimitiveScene scene;
  scene.AddRectangle(Pose(0.1, 0.0, 0.0), 1.2, 1.0);
  for (const auto& [pose, size] : boxes) scene.AddBox(pose, size);
  PrimitiveScene::RenderOptions r;
  r.camera_position_S = Eigen::Vector3d(-0.7, 0.0, 0.55);
  r.look_at_S = Eigen::Vector3d(0.0, 0.0, 0.05);
  r.depth_noise_m = 0.002;
  r.seed = 5;
  Seen s{scene.Render(r), {}};
  s.scene = Segmenter(options).Run(s.rendered.cloud_C);
  return s;
}

/// Distance from p to the surface of a box (size around its pose's origin), and p in the box's frame.
double BoxSurfaceDistance(const Eigen::Isometry3d& pose, const Eigen::Vector3d& size,
                          const Eigen::Vector3d& p_S, Eigen::Vector3d* local = nullptr) {
  const Eigen::Vector3d q = pose.inverse() * p_S;
  if (local) *local = q;
  const Eigen::Vector3d d = q.cwiseAbs() - 0.5 * size;
  return d.maxCoeff() > 0.0 ? d.cwiseMax(0.0).norm() : -d.maxCoeff();
}

// A box turned 35° about the vertical, seen from the front: two of its side faces and its top are seen, the
// other two are hidden. The mirror planes found are its two mid-planes, and the completion lies on the
// hidden faces (the paper's one-view estimate has nothing there).
TEST(Symmetry, ATurnedBoxIsCompletedOnItsTwoHiddenFaces) {
  const Eigen::Isometry3d pose = Pose(0.0, 0.0, 0.05, 35.0);
  const Eigen::Vector3d size(0.06, 0.10, 0.10);
  const Seen s = SeeBoxes({{pose, size}});
  const Eigen::Isometry3d T_SW = s.T_SW();
  ASSERT_EQ(s.scene.symmetry_planes.size(), 2u);
  for (const MirrorPlane& m : s.scene.symmetry_planes) {
    EXPECT_TRUE(m.accepted) << m.violation_fraction;
    EXPECT_LE(m.violation_fraction, 0.03);
    EXPECT_NEAR(m.normal_W.norm(), 1.0, 1e-12);
    EXPECT_NEAR(m.normal_W.z(), 0.0, 1e-12);
    // Parallel to one of the box's faces (within the 3° search step and noise) and through its centre.
    const Eigen::Vector3d n_box = pose.linear().transpose() * (T_SW.linear() * m.normal_W);
    EXPECT_GT(std::max(std::abs(n_box.x()), std::abs(n_box.y())), std::cos(4.0 * std::numbers::pi / 180.0))
        << n_box.transpose();
    const Eigen::Vector3d centre_W = T_SW.inverse() * pose.translation();
    EXPECT_NEAR(m.normal_W.dot(centre_W), m.offset_m, 0.006);
  }
  const PointCloud& c = s.scene.completion_W;
  ASSERT_GE(c.size(), 30);
  ASSERT_TRUE(c.has_normals());
  int hidden = 0;
  for (Eigen::Index i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d p_S = T_SW * c.points.col(i).cast<double>();
    Eigen::Vector3d local;
    // Within the offset's resolution (a 2.5 mm scan, 1 cm violation tolerance, 2 mm depth noise), doubled.
    EXPECT_LT(BoxSurfaceDistance(pose, size, p_S, &local), 0.012) << p_S.transpose();
    // The hidden faces are the ones facing away from the camera (at −x of S): +x and −y of the turned box.
    const Eigen::Vector3d n_S = T_SW.linear() * c.normals.col(i).cast<double>();
    hidden += n_S.x() > 0.3;
  }
  EXPECT_GE(hidden, c.size() / 2) << "of " << c.size() << " completion points";
  // Without the completion: nothing.
  Segmenter::Options off;
  off.symmetry = false;
  const Seen plain = SeeBoxes({{pose, size}}, off);
  EXPECT_TRUE(plain.scene.completion_W.empty());
  EXPECT_TRUE(plain.scene.symmetry_planes.empty());
}

// An L of two boxes (a tall one and a low one reaching out to +y) is symmetric only about the plane across
// the camera's view: mirroring about the other would put a low box at −y, over the table the camera sees.
TEST(Symmetry, APlaneWhoseMirrorImageTheCameraWouldHaveSeenIsNotUsed) {
  const Eigen::Isometry3d tall = Pose(0.0, -0.03, 0.06);
  const Eigen::Isometry3d low = Pose(0.0, 0.05, 0.02);
  const Eigen::Vector3d tall_size(0.06, 0.04, 0.12), low_size(0.06, 0.12, 0.04);
  const Seen s = SeeBoxes({{tall, tall_size}, {low, low_size}});
  ASSERT_EQ(s.scene.symmetry_planes.size(), 2u);
  const Eigen::Isometry3d T_SW = s.T_SW();
  int across = 0, rejected_along = 0;
  for (const MirrorPlane& m : s.scene.symmetry_planes) {
    const Eigen::Vector3d n_S = T_SW.linear() * m.normal_W;
    if (std::abs(n_S.x()) > 0.99) across += m.accepted;
    if (std::abs(n_S.y()) > 0.99) rejected_along += !m.accepted;
    if (std::abs(n_S.y()) > 0.99) {
      EXPECT_GT(m.violation_fraction, 0.1);
    }
  }
  EXPECT_EQ(across, 1);
  EXPECT_EQ(rejected_along, 1);
  for (Eigen::Index i = 0; i < s.scene.completion_W.size(); ++i) {
    const Eigen::Vector3d p_S = T_SW * s.scene.completion_W.points.col(i).cast<double>();
    EXPECT_LT(std::min(BoxSurfaceDistance(tall, tall_size, p_S), BoxSurfaceDistance(low, low_size, p_S)),
              0.012)
        << p_S.transpose();
  }
}

// The completion makes the one-view GPIS of the turned box closer to the box on its hidden side; a touch
// there takes precedence over the completion points near it.
TEST(Symmetry, TheCompletionBringsTheGpisToTheHiddenFacesAndGivesWayToTouches) {
  const Eigen::Isometry3d pose = Pose(0.0, 0.0, 0.05, 35.0);
  const Eigen::Vector3d size(0.06, 0.10, 0.10);
  const Seen s = SeeBoxes({{pose, size}});
  const Eigen::Isometry3d T_SW = s.T_SW();
  const gpis::Gpis gp;
  const gpis::Model with = gp.Fit(s.scene.reduced_W, {}, {}, s.scene.completion_W);
  const gpis::Model without = gp.Fit(s.scene.reduced_W);
  EXPECT_EQ(with.report().completion_points, s.scene.completion_W.size());
  EXPECT_EQ(without.report().completion_points, 0);
  // At the hidden faces' centres the estimated surface is less than half as far with the completion as
  // without (measured: 4.3 cm without on the long face, 1.6 cm with).
  const Eigen::Vector3d hidden_S[] = {pose * Eigen::Vector3d(0.5 * size.x(), 0.0, 0.0),
                                      pose * Eigen::Vector3d(0.0, -0.5 * size.y(), 0.0)};
  for (const Eigen::Vector3d& p_S : hidden_S) {
    const Eigen::Vector3d p_W = T_SW.inverse() * p_S;
    const gpis::Prediction a = with.Predict(p_W), b = without.Predict(p_W);
    // |f| / |∇f|: about the distance to the estimated surface.
    const double d_with = std::abs(a.mean) / a.gradient.norm(),
                 d_without = std::abs(b.mean) / b.gradient.norm();
    EXPECT_LT(d_with, 0.02) << p_S.transpose() << ": " << d_with << " vs " << d_without;
    EXPECT_LT(d_with, 0.5 * d_without) << p_S.transpose() << ": " << d_with << " vs " << d_without;
  }
  // A touch at one completion point: it and those within the clearance are dropped.
  Contact touch;
  touch.point = s.scene.completion_W.points.col(0).cast<double>();
  const gpis::Model touched = gp.Fit(s.scene.reduced_W, {touch}, {}, s.scene.completion_W);
  int near = 0;
  for (Eigen::Index i = 0; i < s.scene.completion_W.size(); ++i)
    near += (s.scene.completion_W.points.col(i).cast<double>() - touch.point).norm() <
            gp.options().completion_contact_clearance_m;
  EXPECT_GE(near, 1);
  EXPECT_EQ(touched.report().completion_dropped, near);
  EXPECT_EQ(touched.report().completion_points, s.scene.completion_W.size() - near);
}

TEST(Symmetry, OptionsAreValidatedWithFieldValueAndRule) {
  SymmetryOptions o;
  o.angle_step_deg = 0.0;
  testing::ExpectThrowWith<InvalidArgument>([&] { o.Validate(); }, {"angle_step_deg = 0"});
  o = {};
  o.max_violation_fraction = 1.5;
  testing::ExpectThrowWith<InvalidArgument>([&] { o.Validate(); }, {"max_violation_fraction = 1.5"});
  o = {};
  o.max_points = -1;
  testing::ExpectThrowWith<InvalidArgument>([&] { o.Validate(); }, {"max_points = -1"});
  Segmenter::Options s;
  s.symmetry_options.cone_rad = 0.0;
  testing::ExpectThrowWith<InvalidArgument>([&] { Segmenter{s}; }, {"cone_rad = 0"});
}

}  // namespace
}  // namespace vhgrasp::perception
