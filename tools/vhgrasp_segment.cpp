// vhgrasp-segment: S1 visual perception on a table-top scene cloud.

#include <cstdio>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli_common.hpp"
#include "vhgrasp/io/cloud_io.hpp"
#include "vhgrasp/perception/segmenter.hpp"

namespace {

using vhgrasp::cli::ToJson;

nlohmann::ordered_json SceneJson(const vhgrasp::perception::SegmentedScene& s) {
  nlohmann::ordered_json j;
  j["plane"] = {{"normal", ToJson(Eigen::Vector3d(s.plane_C.head<3>()))}, {"d", s.plane_C[3]}};
  j["T_CW"] = ToJson(s.T_CW);
  j["object"] = {{"points", s.object_W.size()},
                 {"reduced", s.reduced_W.size()},
                 {"bbox_min", ToJson(s.bbox_min_W)},
                 {"bbox_max", ToJson(s.bbox_max_W)},
                 {"extent", ToJson(s.extent_W())}};
  j["clusters"] = nlohmann::ordered_json::array();
  for (const auto& c : s.clusters) {
    j["clusters"].push_back(
        {{"points", c.points}, {"centroid", ToJson(c.centroid_W)}, {"extent", ToJson(c.extent_W)}});
  }
  j["timings_ms"] = ToJson(s.timings);
  return j;
}

void PrintTable(const std::string& path, const vhgrasp::io::CloudReadResult& input,
                const vhgrasp::perception::SegmentedScene& s) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(3);
  o << "scene        " << path << " (" << input.points_in_file << " points, " << input.dropped_non_finite
    << " non-finite dropped)\n";
  const auto& table = s.planes[static_cast<std::size_t>(s.chosen_plane)];
  o << "table plane  n = (" << s.plane_C[0] << ", " << s.plane_C[1] << ", " << s.plane_C[2]
    << "), d = " << s.plane_C[3] << " m in C  [plane " << s.chosen_plane + 1 << " of " << s.planes.size()
    << ", tilt " << std::setprecision(1) << table.tilt_deg << " deg from up]\n"
    << std::setprecision(3);
  const Eigen::Vector3d e = s.extent_W();
  o << "object       cluster " << s.chosen_cluster << ": " << s.object_W.size() << " points, "
    << s.reduced_W.size() << " reduced\n";
  o << "extent (W)   x " << e.x() << " m, y " << e.y() << " m, z " << e.z() << " m\n";
  o << "clusters     #   points   centroid_W (m)             extent_W (m)\n";
  for (std::size_t i = 0; i < s.clusters.size(); ++i) {
    const auto& c = s.clusters[i];
    char line[160];
    std::snprintf(line, sizeof line,
                  "           %3zu %8zu   (%6.3f, %6.3f, %6.3f)   (%5.3f, %5.3f, %5.3f)%s\n", i, c.points,
                  c.centroid_W.x(), c.centroid_W.y(), c.centroid_W.z(), c.extent_W.x(), c.extent_W.y(),
                  c.extent_W.z(), static_cast<int>(i) == s.chosen_cluster ? "  <- object" : "");
    o << line;
  }
  o << "timings (ms) " << std::setprecision(1);
  o << s.timings.Report() << "\n";
  for (const auto& note : s.notes) o << "note         " << note << "\n";
  std::cout << o.str();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "vhgrasp-segment: S1 visual perception. Finds the table plane in a scene cloud (PCD or PLY, frame C, "
      "sensor "
      "origin from VIEWPOINT), segments the object on it, estimates outward normals, builds the scene frame "
      "W and "
      "reduces the object to ~100 observations for the GPIS.\nExit codes: 0 ok, 1 usage, 2 bad input, 3 no "
      "object."};
  std::string scene_path;
  std::string out_path;
  std::string encoding = "binary";
  bool json = false;
  vhgrasp::perception::Segmenter::Options o;
  std::optional<Eigen::Vector3d> nearest;
  std::vector<double> crop;
  std::string choice = "largest";
  app.add_option("SCENE", scene_path, "scene cloud (.pcd or .ply)")->required();
  app.add_option("--out", out_path,
                 "write the object's points with outward normals, in C, to this .pcd or .ply");
  app.add_option("--encoding", encoding, "PCD encoding of --out: ascii, binary, binary_compressed")
      ->capture_default_str();
  app.add_flag("--json", json, "print the result as one JSON object instead of a table");
  app.add_option("--cluster,--cluster_index", o.cluster_index,
                 "take this cluster (0-based, as listed, largest first) instead of the default choice");
  app.add_option("--cluster_choice", choice,
                 "default choice of the object: largest, or nearest (to --nearest_to_C)")
      ->capture_default_str();
  vhgrasp::cli::AddVector3(app, "--nearest_to_C", nearest, "point in C [m] for --cluster_choice nearest");
  vhgrasp::cli::AddVector3(app, "--up_C", o.up_C,
                           "up direction in C (default: 0 -1 0, up for a head camera's optical frame)");
  app.add_option("--crop_box_C", crop,
                 "crop box in C before anything else [m]: xmin ymin zmin xmax ymax zmax")
      ->expected(6);
  app.add_option("--max_range_m", o.max_range_m, "drop points farther from the sensor [m]")
      ->capture_default_str();
  app.add_option("--voxel_leaf_m", o.voxel_leaf_m, "voxel size for planes and clustering [m]")
      ->capture_default_str();
  app.add_option("--plane_distance_m", o.plane_distance_m, "RANSAC plane inlier distance [m]")
      ->capture_default_str();
  app.add_option("--plane_max_iterations", o.plane_max_iterations, "RANSAC iterations per plane")
      ->capture_default_str();
  app.add_option("--max_planes", o.max_planes, "planes extracted before choosing the table")
      ->capture_default_str();
  app.add_option("--min_plane_fraction", o.min_plane_fraction, "smallest plane, as a fraction of the points")
      ->capture_default_str();
  app.add_option("--max_tilt_deg", o.max_tilt_deg, "largest table tilt from up [deg]")->capture_default_str();
  app.add_option("--parallel_tolerance_deg", o.parallel_tolerance_deg,
                 "planes this close in tilt are parallel; the one nearest the sensor is the table [deg]")
      ->capture_default_str();
  app.add_option("--max_height_m", o.max_height_m, "highest object point above the table [m]")
      ->capture_default_str();
  app.add_option("--cluster_tolerance_m", o.cluster_tolerance_m, "Euclidean clustering distance [m]")
      ->capture_default_str();
  app.add_option("--min_cluster_points", o.min_cluster_points, "smallest cluster, in downsampled points")
      ->capture_default_str();
  app.add_option("--object_leaf_m", o.object_leaf_m,
                 "keep one object point per cube of this side before smoothing [m]; 0 keeps all")
      ->capture_default_str();
  app.add_option("--outlier_neighbors", o.outlier_neighbors, "statistical outlier removal: neighbours")
      ->capture_default_str();
  app.add_option("--outlier_stddev", o.outlier_stddev, "statistical outlier removal: standard deviations")
      ->capture_default_str();
  app.add_option("--smoothing_radius_m", o.smoothing_radius_m,
                 "moving-least-squares radius for smoothing the object [m]; 0: none")
      ->capture_default_str();
  app.add_option("--normal_neighbors", o.normal_neighbors, "neighbours for PCA normal estimation")
      ->capture_default_str();
  app.add_option("--reduced_points", o.reduced_points, "observations kept for the GPIS")
      ->capture_default_str();
  if (auto code = vhgrasp::cli::Parse(app, argc, argv)) return *code;

  return vhgrasp::cli::Guard("vhgrasp-segment", vhgrasp::cli::kNoObject, [&] {
    o.cluster_choice = vhgrasp::perception::ParseClusterChoice(choice);
    if (nearest) o.nearest_to_C = *nearest;
    if (!crop.empty()) {
      o.crop_box_C = Eigen::AlignedBox3d(Eigen::Vector3d(crop[0], crop[1], crop[2]),
                                         Eigen::Vector3d(crop[3], crop[4], crop[5]));
    }
    const auto pcd_encoding = vhgrasp::io::ParsePcdEncoding(encoding);
    const vhgrasp::perception::Segmenter segmenter(o);
    const auto input = vhgrasp::io::ReadCloud(scene_path);
    const auto scene = segmenter.Run(input.cloud);
    if (!out_path.empty()) vhgrasp::io::WriteCloud(out_path, scene.ObjectInCloudFrame(), pcd_encoding);
    if (json) {
      std::cout << SceneJson(scene).dump(2) << "\n";
    } else {
      PrintTable(scene_path, input, scene);
    }
    if (!out_path.empty())
      std::cerr << "wrote " << out_path << " (" << scene.object_W.size() << " points, frame C)\n";
    return vhgrasp::cli::kSuccess;
  });
}
