#pragma once
/// \file
/// S2 tactile exploration: where to touch next (the simplified next-best-touch of Ottenhaus et al. 2019,
/// §III-B: the most uncertain point of the estimated surface on the side the camera did not see).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "vhgrasp/core/contact.hpp"
#include "vhgrasp/core/point_cloud.hpp"
#include "vhgrasp/core/triangle_mesh.hpp"
#include "vhgrasp/gpis/gpis.hpp"

namespace vhgrasp::exploration {

/// A place to touch and the direction to move the fingertip along.
struct TouchTarget {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< on the estimated surface [m]
  /// Unit; the negative estimated outward normal, levelled when it would rise from under the table.
  Eigen::Vector3d approach = Eigen::Vector3d::UnitZ();
  double variance = 0.0;  ///< GP variance of f at the point
};

/// Ranks touch targets on the current estimate. Candidates are the vertices of the GPIS mesh that the camera
/// did not see — their estimated outward normal faces away from the sensor and no observed point (visual or
/// tactile) lies within min_observed_distance_m — above the table, not facing down at it; they are taken by
/// decreasing GP variance, each at least min_separation_m from the ones before and from earlier touches.
/// Needs only the GPIS, its mesh, the observations and the sensor origin, so it serves a real robot as well
/// as the simulator. Const and thread-safe.
class TouchPlanner {
 public:
  struct Options {
    /// Targets returned at most (best first).
    int max_targets = 10;
    /// A vertex this close to an observed point counts as seen [m].
    double min_observed_distance_m = 0.015;
    /// Targets keep at least this distance from each other and from earlier touches [m].
    double min_separation_m = 0.02;
    /// Targets lie at least this high above the table plane [m] (a 1 cm fingertip needs room).
    double min_height_m = 0.015;
    /// A target whose estimated normal points down more steeply than this below the horizontal would be
    /// reached from under the table: skipped [deg].
    double max_downward_normal_deg = 30.0;

    void Validate() const;
  };

  TouchPlanner();
  explicit TouchPlanner(Options options);
  const Options& options() const { return options_; }

  /// Targets on surface (the marching-cubes mesh of model, with its GP variance per vertex; computed when
  /// absent), all in one frame: observed = every observed surface point, touches = earlier contacts,
  /// sensor_origin = the camera centre, table_plane = (n, d) with n up and n·p + d = 0, if known. Returns
  /// fewer targets (or none) when fewer candidates qualify.
  std::vector<TouchTarget> Plan(const gpis::Model& model, const TriangleMesh& surface,
                                const PointCloud& observed, const std::vector<Contact>& touches,
                                const Eigen::Vector3d& sensor_origin,
                                const std::optional<Eigen::Vector4d>& table_plane) const;

 private:
  Options options_;
};

}  // namespace vhgrasp::exploration
