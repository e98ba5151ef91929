#pragma once
/// \file
/// Reading the grasps file written by the planner and the ground truth of a simulated scene (design §6).

#include <Eigen/Geometry>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "vhgrasp/core/grasp.hpp"
#include "vhgrasp/core/timer.hpp"

namespace vhgrasp::io {

/// The parts of a grasps file ("vhgrasp.grasps/1") that readers need.
struct GraspsFile {
  std::string frame;  ///< "C", "W" or "object"
  std::string hand;   ///< may be empty
  std::optional<Eigen::Isometry3d> T_CW;
  std::vector<Eigen::Isometry3d> poses;  ///< each grasp's TCP pose in `frame`
  std::vector<std::string> preshapes;    ///< each grasp's `preshape` ("open" when it has none)
};

/// Reads a grasps JSON file. Only `frame` and each grasp's `pose` (a 4×4 array of rows) are required; a
/// grasp's `preshape` is read when present.
/// Throws IoError or FormatError naming the file and the field ("grasps[2].pose: expected a 4×4 rigid
/// transform").
GraspsFile ReadGrasps(const std::filesystem::path& path);

/// A simulated scene's ground truth ("vhgrasp.truth/1"): p_C = T_C_object · (scale · p_mesh).
struct Truth {
  std::filesystem::path mesh;  ///< resolved against the truth file's folder when relative
  double scale = 1.0;
  Eigen::Isometry3d T_C_object = Eigen::Isometry3d::Identity();
  /// The table the object rests on, in C: (n, d) with n a unit normal pointing up (toward the object's side)
  /// and n·p + d = 0 (`table_C`, optional: files written before it have none).
  std::optional<Eigen::Vector4d> table_C;
};

Truth ReadTruth(const std::filesystem::path& path);
/// Writes a truth file (what vhgrasp-sim --truth writes), the mesh path relative to the file's folder (so a
/// folder holding both can move). Atomic.
void WriteTruth(const std::filesystem::path& path, const Truth& truth);

/// What vhgrasp-plan writes: ranked grasps in W and the scene frame, for the grasps file of design §6.
struct GraspsDocument {
  std::string hand;
  /// What ranked the grasps: "baseline" (score = the planner's ε on the estimate) or "dnn" (score = the
  /// network's P_G); empty: not written.
  std::string scorer;
  Eigen::Isometry3d T_CW = Eigen::Isometry3d::Identity();
  std::vector<Grasp> grasps_W;  ///< best first; rank = position + 1
  Timings timings;              ///< written as timings_ms
  std::string report;
};

/// The grasps file of design §6 as JSON text: "format" "vhgrasp.grasps/1", "frame" "C", "hand", "T_CW",
/// "scorer", "grasps" in C (rank, score, baseline_score, network_p_g, planner, preshape, quality, pose,
/// position, quaternion_wxyz, approach, joints, contacts) and the same in W under "grasps_W", "timings_ms",
/// "report". score is what the grasps were ranked by; baseline_score the planner's ε (= quality);
/// network_p_g the network's P_G (null unless the scorer is dnn).
std::string FormatGrasps(const GraspsDocument& document);

/// Writes FormatGrasps(document) to path, atomically. Throws IoError.
void WriteGrasps(const std::filesystem::path& path, const GraspsDocument& document);

}  // namespace vhgrasp::io
