#pragma once
/// \file
/// S1's symmetry completion: the hidden side of an object seen once, guessed by mirroring what was seen about
/// vertical planes the free space allows (after Bohg et al. 2011, "Mind the gap"), for the GPIS (design §5).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "vhgrasp/core/point_cloud.hpp"

namespace vhgrasp::perception {

/// A vertical mirror plane in W, {p : normal·p = offset}, normal horizontal and unit, pointing away from the
/// sensor.
struct MirrorPlane {
  Eigen::Vector3d normal_W = Eigen::Vector3d::UnitX();
  double offset_m = 0.0;
  /// Of the object's probe points mirrored about it, the fraction the sensor saw through (nearer than what
  /// it saw in their direction by more than the tolerance).
  double violation_fraction = 1.0;
  /// Mean |cos| of the angle between the plane's normal and the seen surface's normals where it crosses
  /// the plane (0: at right angles, as on a symmetry plane; 1: no crossing seen).
  double crossing_misalignment = 1.0;
  /// Some offset within the seen surface's span is crossed by SymmetryOptions::min_crossing_points of its
  /// points (false: offset_m and the fractions are not measured).
  bool crossed = false;
  /// violation_fraction and crossing_misalignment within SymmetryOptions' limits.
  bool accepted = false;

  /// The mirror image of a point, and of a direction.
  Eigen::Vector3d Mirror(const Eigen::Vector3d& p) const {
    return p - 2.0 * (normal_W.dot(p) - offset_m) * normal_W;
  }
  Eigen::Vector3d MirrorDirection(const Eigen::Vector3d& d) const {
    return d - 2.0 * normal_W.dot(d) * normal_W;
  }
};

struct SymmetryOptions {
  /// Mirror planes are tried every this many degrees of azimuth, over [0°, 180°).
  double angle_step_deg = 3.0;
  /// And, for each azimuth, at offsets this far apart [m].
  double offset_step_m = 0.0025;
  /// A mirrored point nearer the sensor than the surface seen in its direction by more than this is in
  /// seen free space: a violation [m].
  double violation_tolerance_m = 0.01;
  /// The z-buffer's cells: cones of this apex angle around the rays [rad]; each takes the nearest range of
  /// its 3 × 3 neighbourhood (a mirror image just beyond the silhouette is not seen through).
  double cone_rad = 0.004;
  /// A plane is used when at most this fraction of the mirrored probes are violations.
  double max_violation_fraction = 0.03;
  /// The seen surface crossing a plane: the probes within this distance of it [m], at least this many.
  double crossing_band_m = 0.005;
  int min_crossing_points = 8;
  /// A plane is used when the mean |cos| between its normal and the crossing probes' normals is at most
  /// this (0.42: 65° on average).
  double max_crossing_misalignment = 0.42;
  /// Mirrored points nearer than this to an observed object point add nothing and are dropped [m].
  double min_new_distance_m = 0.01;
  /// At most this many object points (evenly strided) probe each plane.
  int probes = 800;
  /// At most this many completion points (farthest-point sampled).
  int max_points = 60;

  /// Throws InvalidArgument naming the field, its value and the rule.
  void Validate() const;
};

/// What the completion found.
struct SymmetryCompletion {
  /// The planes tried: the best azimuth's and the one perpendicular to it (empty when nothing was tried).
  std::vector<MirrorPlane> planes;
  /// The completion: the reduced observations mirrored about each accepted plane (and about both when both
  /// are), with mirrored normals, where the sensor did not see through them and away from the observed
  /// points. Empty when no plane was accepted.
  PointCloud points_W;
  std::string note;  ///< one line for S1's report
};

/// Mirrors the object's points about vertical planes (W: z up, the table at z = 0) and keeps the planes whose
/// mirror image the sensor could not have seen through. object_W: the object's observed points with outward
/// normals (the probes); reduced_W: those the completion mirrors (with normals); scene_W: every point the
/// sensor saw (the z-buffer), sensor_W: its origin. For each azimuth, of the offsets whose violations are
/// within 1 % (at least 2 probes) of the azimuth's fewest and that the seen surface crosses, the one the
/// surface crosses most nearly at right angles (the z-buffer dilated by one cell); the best azimuth has the
/// least violation fraction + 0.1 × crossing misalignment, ties to the smaller angle. Deterministic.
SymmetryCompletion CompleteBySymmetry(const PointCloud& object_W, const PointCloud& reduced_W,
                                      const Eigen::Matrix3Xf& scene_W, const Eigen::Vector3d& sensor_W,
                                      const SymmetryOptions& options = {});

}  // namespace vhgrasp::perception
