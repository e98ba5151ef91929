// exploration::TouchPlanner and exploration::TouchExplorer on a half-seen sphere.

#include "vhgrasp/exploration/touch_planner.hpp"

#include <gtest/gtest.h>

#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/random.hpp"
#include "vhgrasp/exploration/touch_explorer.hpp"
#include "vhgrasp/meshing/marching_cubes.hpp"

namespace vhgrasp::exploration {
namespace {

/// Points with outward normals on the half of a sphere (radius r, centre c) that faces the sensor.
PointCloud FrontHalf(const Eigen::Vector3d& c, double r, const Eigen::Vector3d& sensor, int n) {
  PointCloud cloud;
  std::vector<Eigen::Vector3d> p;
  Rng rng(3);
  while (static_cast<int>(p.size()) < n) {
    const Eigen::Vector3d u = rng.UnitVector();
    if (u.dot(sensor - c) > 0.2 * (sensor - c).norm() && u.z() > -0.5) p.push_back(u);
  }
  cloud.points.resize(3, n);
  cloud.normals.resize(3, n);
  for (int i = 0; i < n; ++i) {
    cloud.points.col(i) = (c + r * p[static_cast<std::size_t>(i)]).cast<float>();
    cloud.normals.col(i) = p[static_cast<std::size_t>(i)].cast<float>();
  }
  return cloud;
}

struct HalfSphere {
  Eigen::Vector3d centre{0, 0, 0.05};
  double radius = 0.05;
  Eigen::Vector3d sensor{-0.8, 0, 0.6};
  PointCloud seen = FrontHalf(centre, radius, sensor, 120);
};

TEST(TouchPlanner, TargetsLieOnTheUnseenSideByDecreasingVarianceAndApart) {
  const HalfSphere h;
  const gpis::Model model = gpis::Gpis().Fit(h.seen);
  const TriangleMesh mesh = meshing::MarchingCubes().Run(model).mesh;
  const TouchPlanner planner;
  const std::vector<TouchTarget> targets =
      planner.Plan(model, mesh, h.seen, {}, h.sensor, Eigen::Vector4d(0, 0, 1, 0));
  ASSERT_GE(targets.size(), 3u);
  for (std::size_t i = 0; i < targets.size(); ++i) {
    const TouchTarget& t = targets[i];
    EXPECT_NEAR(t.approach.norm(), 1.0, 1e-9);
    EXPECT_LT((-t.approach).dot(h.sensor - t.point), 0.0);  // faces away from the sensor
    EXPECT_GE(t.point.z(), planner.options().min_height_m);
    EXPECT_LE(t.approach.z(), 1e-12);  // never up from under the table
    if (i > 0) {
      EXPECT_LE(t.variance, targets[i - 1].variance);
    }
    for (std::size_t j = 0; j < i; ++j) {
      EXPECT_GE((t.point - targets[j].point).norm(), planner.options().min_separation_m);
    }
    // Unseen: no observed point within min_observed_distance_m.
    const double nearest = (h.seen.points.cast<double>().colwise() - t.point).colwise().norm().minCoeff();
    EXPECT_GT(nearest, planner.options().min_observed_distance_m);
  }
  // The most uncertain target is on the far side of the sphere from the sensor.
  EXPECT_GT((targets[0].point - h.centre).dot((h.centre - h.sensor).normalized()), 0.0);
  // An earlier touch keeps targets away from it.
  const std::vector<Contact> touched = {Contact{targets[0].point, std::nullopt, ""}};
  for (const TouchTarget& t : planner.Plan(model, mesh, h.seen, touched, h.sensor, std::nullopt)) {
    EXPECT_GE((t.point - targets[0].point).norm(), planner.options().min_separation_m);
  }
}

TEST(TouchExplorer, MakesTheTouchesAskedForAndSkipsMisses) {
  const HalfSphere h;
  TouchExplorer::Options o;
  o.touches = 2;
  int calls = 0;
  // A fake probe: the first target of every touch misses; the next lands on the true sphere.
  const TouchFunction probe = [&](const TouchTarget& t) -> std::optional<Contact> {
    ++calls;
    if (calls % 2 == 1) return std::nullopt;
    const Eigen::Vector3d p = h.centre + h.radius * (t.point - h.centre).normalized();
    return Contact{p, (p - h.centre).normalized(), "fingertip"};
  };
  std::vector<int> fits;
  o.on_fit = [&](int touches, const gpis::Model&, const TriangleMesh&) { fits.push_back(touches); };
  const ExplorationResult r =
      TouchExplorer(o).Run(h.seen, h.seen, h.sensor, Eigen::Vector4d(0, 0, 1, 0), {}, probe);
  EXPECT_EQ(r.contacts.size(), 2u);
  EXPECT_EQ(r.attempts.size(), 4u);
  EXPECT_EQ(r.misses(), 2);
  EXPECT_EQ(fits, (std::vector<int>{0, 1, 2}));
  EXPECT_FALSE(r.contacts[0].normal.has_value());  // normals withheld by default
  ASSERT_TRUE(r.attempts[1].contact.has_value());
  EXPECT_TRUE(r.attempts[1].contact->normal.has_value());  // ...but kept in the attempt record
  EXPECT_EQ(r.model->report().tactile_points, 2);

  // A probe that always misses stops the loop with a note.
  const ExplorationResult none = TouchExplorer(o).Run(h.seen, h.seen, h.sensor, std::nullopt, {},
                                                      [](const TouchTarget&) { return std::nullopt; });
  EXPECT_TRUE(none.contacts.empty());
  ASSERT_EQ(none.notes.size(), 1u);
  EXPECT_NE(none.notes[0].find("all missed"), std::string::npos);
  o.touches = 21;
  testing::ExpectThrowWith<InvalidArgument>([&] { TouchExplorer{o}; }, {"touches = 21"});
}

}  // namespace
}  // namespace vhgrasp::exploration
