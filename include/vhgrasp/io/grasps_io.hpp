#pragma once
/// \file
/// Reading the grasps file written by the planner and the ground truth of a simulated scene (design §6).

#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace vhgrasp::io {

/// The parts of a grasps file ("vhgrasp.grasps/1") that readers need.
struct GraspsFile {
  std::string frame;  ///< "C", "W" or "object"
  std::string hand;   ///< may be empty
  std::optional<Eigen::Isometry3d> T_CW;
  std::vector<Eigen::Isometry3d> poses;  ///< each grasp's TCP pose in `frame`
};

/// Reads a grasps JSON file. Only `frame` and each grasp's `pose` (a 4×4 array of rows) are required.
/// Throws IoError or FormatError naming the file and the field ("grasps[2].pose: expected a 4×4 rigid
/// transform").
GraspsFile ReadGrasps(const std::filesystem::path& path);

/// A simulated scene's ground truth ("vhgrasp.truth/1"): p_C = T_C_object · (scale · p_mesh).
struct Truth {
  std::filesystem::path mesh;  ///< resolved against the truth file's folder when relative
  double scale = 1.0;
  Eigen::Isometry3d T_C_object = Eigen::Isometry3d::Identity();
};

Truth ReadTruth(const std::filesystem::path& path);

}  // namespace vhgrasp::io
