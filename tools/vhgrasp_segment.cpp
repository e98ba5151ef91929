// vhgrasp-segment: S1 visual perception on a table-top scene cloud.

#include <cstdio>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

#include "cli_common.hpp"
#include "vhgrasp/io/cloud_io.hpp"
#include "vhgrasp/perception/segmentation_score.hpp"
#include "vhgrasp/perception/segmenter.hpp"

namespace {

using vhgrasp::cli::ToJson;

nlohmann::ordered_json SceneJson(const vhgrasp::perception::SegmentedScene& s) {
  nlohmann::ordered_json j;
  j["plane"] = {{"normal", ToJson(Eigen::Vector3d(s.plane_C.head<3>()))}, {"d", s.plane_C[3]}};
  j["T_CW"] = ToJson(s.T_CW);
  j["object"] = {{"points", s.object_W.size()},         {"reduced", s.reduced_W.size()},
                 {"free_space", s.free_space_W.size()}, {"completion", s.completion_W.size()},
                 {"bbox_min", ToJson(s.bbox_min_W)},    {"bbox_max", ToJson(s.bbox_max_W)},
                 {"extent", ToJson(s.extent_W())}};
  j["planes"] = nlohmann::ordered_json::array();
  for (std::size_t k = 0; k < s.planes.size(); ++k) {
    const auto& p = s.planes[k];
    j["planes"].push_back({{"normal", ToJson(Eigen::Vector3d(p.coefficients.head<3>()))},
                           {"d", p.coefficients[3]},
                           {"inliers", p.inliers},
                           {"tilt_deg", p.tilt_deg},
                           {"sensor_height_m", p.sensor_height_m},
                           {"points_above", p.points_above},
                           {"rests_on", p.rests_on},
                           {"table", static_cast<int>(k) == s.chosen_plane}});
  }
  j["clusters"] = nlohmann::ordered_json::array();
  for (const auto& c : s.clusters) {
    j["clusters"].push_back(
        {{"points", c.points}, {"centroid", ToJson(c.centroid_W)}, {"extent", ToJson(c.extent_W)}});
  }
  j["chosen_cluster"] = s.chosen_cluster;
  // What each step kept and what the report's notes say (the table's choice, joins, symmetry planes).
  j["counts"] = nlohmann::ordered_json::object();
  for (const auto& [step, count] : s.counts) j["counts"][step] = count;
  j["notes"] = s.notes;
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
  o << vhgrasp::cli::TimingsLine(s.timings) << "\n";
  for (const auto& note : s.notes) o << "note         " << note << "\n";
  std::cout << o.str();
}

nlohmann::ordered_json ScoreJson(const vhgrasp::perception::SegmentationScore& score,
                                 const vhgrasp::perception::SegmentationScoreOptions& o) {
  nlohmann::ordered_json j;
  j["label_group"] = o.label_group;
  j["min_points"] = o.min_points;
  j["min_iou"] = o.min_iou;
  j["objects_scored"] = score.objects.size();
  j["recalled"] = score.Recalled();
  j["split"] = score.Split();
  j["merged"] = score.Merged();
  j["objects"] = nlohmann::ordered_json::array();
  for (const auto& s : score.objects) {
    j["objects"].push_back({{"object", s.object},
                            {"points", s.points},
                            {"best_cluster", s.best_cluster},
                            {"iou", s.iou},
                            {"recalled", s.recalled},
                            {"split", s.split},
                            {"merged", s.merged}});
  }
  return j;
}

void PrintScore(const vhgrasp::perception::SegmentationScore& score,
                const vhgrasp::perception::SegmentationScoreOptions& o) {
  std::ostringstream t;
  t << "labels       object   points  best_cluster   IoU    recalled split merged  (object = label / "
    << o.label_group << ")\n";
  for (const auto& s : score.objects) {
    char line[160];
    std::snprintf(line, sizeof line, "             %6u %8zu  %12d  %5.3f  %-8s %-5s %-5s\n", s.object,
                  s.points, s.best_cluster, s.iou, s.recalled ? "yes" : "no", s.split ? "yes" : "no",
                  s.merged ? "yes" : "no");
    t << line;
  }
  t << "recall       " << score.Recalled() << " of " << score.objects.size()
    << " objects of >= " << o.min_points << " points (IoU >= " << o.min_iou << "); " << score.Split()
    << " split, " << score.Merged() << " merged\n";
  std::cout << t.str();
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
  vhgrasp::perception::SegmentationScoreOptions score;
  app.add_option("SCENE", scene_path, "scene cloud (.pcd or .ply)")->required();
  app.add_option("--out", out_path,
                 "write the object's points with outward normals, in C, to this .pcd or .ply");
  app.add_option("--encoding", encoding, "PCD encoding of --out: ascii, binary, binary_compressed")
      ->capture_default_str();
  app.add_flag("--json", json, "print the result as one JSON object instead of a table");
  const vhgrasp::cli::SegmenterOptions s1(app, o);
  const auto apply_one_view = vhgrasp::cli::AddOneViewOptions(app, o);  // what S1 prepares for the GPIS
  bool labels = false;
  app.add_flag(
      "--labels", labels,
      "score the clusters against the cloud's integer field 'label' (a ground-truth segmentation, as "
      "in mOSD): per object of >= --label_min_points points, the best cluster's intersection over "
      "union, recalled when >= --label_min_iou, split, merged");
  app.add_option("--label_group", score.label_group,
                 "object id = label / this; id 0 is background (mOSD: 10, so 1-9 are the table and 20-29 the "
                 "first object)")
      ->capture_default_str();
  app.add_option("--label_min_points", score.min_points, "objects with fewer labelled points are not scored")
      ->capture_default_str();
  app.add_option("--label_min_iou", score.min_iou, "IoU at which an object counts as recalled")
      ->capture_default_str();
  if (auto code = vhgrasp::cli::Parse(app, argc, argv)) return *code;

  return vhgrasp::cli::Guard("vhgrasp-segment", vhgrasp::cli::kNoObject, [&] {
    vhgrasp::cli::RefuseOutputsOverInputs({{"--out", out_path}}, {scene_path});
    s1.Apply();
    apply_one_view();
    o.label_points = labels;
    score.Validate();
    const auto pcd_encoding = vhgrasp::io::ParsePcdEncoding(encoding);
    const vhgrasp::perception::Segmenter segmenter(o);
    const auto input = vhgrasp::cli::ReadCloud("vhgrasp-segment", scene_path);
    if (labels && input.labels.empty()) {
      throw vhgrasp::FormatError(scene_path, "fields", "--labels: the cloud has no integer field 'label'");
    }
    const auto scene = segmenter.Run(input.cloud);
    std::optional<vhgrasp::perception::SegmentationScore> scored;
    if (labels) scored = vhgrasp::perception::ScoreSegmentation(input.labels, scene.cluster_of_point, score);
    if (!out_path.empty()) vhgrasp::io::WriteCloud(out_path, scene.ObjectInCloudFrame(), pcd_encoding);
    if (json) {
      auto j = SceneJson(scene);
      if (scored) j["labels"] = ScoreJson(*scored, score);
      std::cout << j.dump(2) << "\n";
    } else {
      PrintTable(scene_path, input, scene);
      if (scored) PrintScore(*scored, score);
    }
    if (!out_path.empty())
      std::cerr << "wrote " << out_path << " (" << scene.object_W.size() << " points, frame C)\n";
    return vhgrasp::cli::kSuccess;
  });
}
