// vhgrasp-sim: one simulated scene: an object on a table, a head-camera depth frame, S1, S3 and K touches.

#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli_common.hpp"
#include "vhgrasp/hand/hand_model.hpp"
#include "vhgrasp/io/cloud_io.hpp"
#include "vhgrasp/io/contacts_io.hpp"
#include "vhgrasp/io/grasps_io.hpp"
#include "vhgrasp/pipeline/simulation.hpp"

namespace {

using vhgrasp::cli::ToJson;
namespace sim = vhgrasp::sim;
namespace pipeline = vhgrasp::pipeline;

/// Every stage's time: the scene's (place, render), the pipeline's (S1…) and the explorer's own fits, meshes,
/// plans and touches (prefixed S2_S3_).
vhgrasp::Timings AllTimings(const pipeline::SimulatedPerception& p) {
  vhgrasp::Timings t = p.scene.timings;
  for (const auto& [name, ms] : p.estimate.timings.entries()) t.Add(name, ms);
  for (const auto& [name, ms] : p.estimate.exploration.timings.entries()) t.Add("S2_S3_" + name, ms);
  return t;
}

nlohmann::ordered_json SceneJson(const sim::SimObject& object, const pipeline::SimulatedPerception& p) {
  const sim::SimulatedScene& s = p.scene;
  const pipeline::Estimate& e = p.estimate;
  nlohmann::ordered_json j;
  j["object"] = {{"name", object.name},
                 {"mesh", object.source.string()},
                 {"faces", object.mesh.num_faces()},
                 {"watertight", object.watertight},
                 {"extent_m", ToJson(object.extent_m)}};
  j["placement"] = {{"scale", s.placed.scale},
                    {"T_S_object", ToJson(s.placed.T_S_object)},
                    {"settled", s.placed.settled},
                    {"settle_time_s", s.placed.settle_time_s}};
  j["camera"] = {{"T_S_C", ToJson(s.T_SC)},
                 {"points", s.frame.cloud_C.size()},
                 {"dropped_grazing", s.frame.dropped_grazing},
                 {"out_of_range", s.frame.out_of_range}};
  j["T_C_object"] = ToJson(s.T_C_object());
  j["T_CW"] = ToJson(e.scene.T_CW);
  j["segmented"] = {{"points", e.scene.object_W.size()},
                    {"reduced", e.scene.reduced_W.size()},
                    {"free_space", e.scene.free_space_W.size()},
                    {"completion", e.scene.completion_W.size()}};
  nlohmann::ordered_json planes = nlohmann::ordered_json::array();
  for (const auto& m : e.scene.symmetry_planes) {
    planes.push_back({{"normal_W", ToJson(m.normal_W)},
                      {"offset_m", m.offset_m},
                      {"violation_fraction", m.violation_fraction},
                      {"used", m.accepted}});
  }
  j["symmetry_planes"] = planes;
  nlohmann::ordered_json attempts = nlohmann::ordered_json::array();
  const Eigen::Isometry3d& T_CW = e.scene.T_CW;
  for (std::size_t i = 0; i < e.exploration.attempts.size(); ++i) {
    const auto& a = e.exploration.attempts[i];
    nlohmann::ordered_json t = {{"touch", a.touch + 1},
                                {"result", std::string(sim::ToString(p.touch_outcomes[i].result))},
                                {"target_C", ToJson(Eigen::Vector3d(T_CW * a.target.point))},
                                {"approach_C", ToJson(Eigen::Vector3d(T_CW.linear() * a.target.approach))},
                                {"variance", a.target.variance},
                                {"touched", a.contact.has_value()}};
    if (a.contact) t["contact_C"] = ToJson(Eigen::Vector3d(T_CW * a.contact->point));
    attempts.push_back(t);
  }
  j["touches"] = attempts;
  nlohmann::ordered_json errors = nlohmann::ordered_json::array();
  for (const auto& err : p.errors) {
    errors.push_back({{"touches", err.touches},
                      {"unseen_mean_m", err.unseen_mean_m},
                      {"all_mean_m", err.all_mean_m},
                      {"volume_ratio", err.volume_ratio}});
  }
  j["estimate_error"] = errors;
  j["timings_ms"] = ToJson(AllTimings(p));
  j["notes"] = e.exploration.notes;
  return j;
}

void PrintTable(const sim::SimObject& object, const pipeline::SimulatedPerception& p) {
  const sim::SimulatedScene& s = p.scene;
  const pipeline::Estimate& e = p.estimate;
  std::ostringstream o;
  o << std::fixed << std::setprecision(3);
  o << "object       " << object.Report() << "\n";
  o << "placement    " << s.placed.Report() << "\n";
  const Eigen::Vector3d c = s.T_SC.translation();
  o << "camera (S)   at (" << c.x() << ", " << c.y() << ", " << c.z() << ") m; " << s.frame.cloud_C.size()
    << " points (" << s.frame.dropped_grazing << " dropped at grazing angles, " << s.frame.out_of_range
    << " out of range)\n";
  o << "S1           " << e.scene.object_W.size() << " object points, " << e.scene.reduced_W.size()
    << " reduced, " << e.scene.completion_W.size() << " completion\n";
  o << "touches      #  result            variance  target_C (m)               contact_C (m)\n";
  const Eigen::Isometry3d& T_CW = e.scene.T_CW;
  for (std::size_t i = 0; i < e.exploration.attempts.size(); ++i) {
    const auto& a = e.exploration.attempts[i];
    const Eigen::Vector3d t = T_CW * a.target.point;
    char line[200];
    std::snprintf(line, sizeof line, "           %3d  %-16s  %8.5f  (%6.3f, %6.3f, %6.3f)", a.touch + 1,
                  std::string(sim::ToString(p.touch_outcomes[i].result)).c_str(), a.target.variance, t.x(),
                  t.y(), t.z());
    o << line;
    if (a.contact) {
      const Eigen::Vector3d q = T_CW * a.contact->point;
      std::snprintf(line, sizeof line, "   (%6.3f, %6.3f, %6.3f)", q.x(), q.y(), q.z());
      o << line;
    }
    o << "\n";
  }
  for (const auto& err : p.errors) {
    o << "error        after " << err.touches << " touch(es): unseen side " << std::setprecision(1)
      << err.unseen_mean_m * 1000.0 << " mm, whole surface " << err.all_mean_m * 1000.0
      << " mm (mean distance of the true surface to the estimate); volume " << std::setprecision(2)
      << err.volume_ratio << " x the true one\n"
      << std::setprecision(3);
  }
  o << vhgrasp::cli::TimingsLine(AllTimings(p)) << "\n";
  for (const auto& n : e.scene.notes) o << "note (S1)    " << n << "\n";
  for (const auto& n : e.exploration.notes) o << "note         " << n << "\n";
  std::cout << o.str();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "vhgrasp-sim: one simulated scene. Places OBJECT_MESH (any format assimp reads, metres) on a table in "
      "a "
      "random stable pose (Bullet), renders it with a PrimeSense-like depth camera in front of and above it "
      "(Embree; Nguyen et al. 2012 noise, disparity quantization), runs S1 on the cloud, fits the GPIS (S3) "
      "and makes K simulated touches where the estimate is most uncertain on the unseen side (S2). Writes "
      "the "
      "cloud (frame C, VIEWPOINT), the contacts (CSV, frame C) and the ground truth (vhgrasp.truth/1).\n"
      "Exit codes: 0 ok, 1 usage, 2 bad input, 3 no object found in the rendered cloud."};
  std::string mesh_path, out_path, contacts_path, truth_path, encoding = "binary_compressed",
                                                              noise = "nguyen2012";
  std::uint64_t seed = 1;
  bool json = false;
  sim::ObjectLibrary::Options lib;
  sim::SceneSimulator::Options o;
  pipeline::Pipeline::Options po;
  pipeline::SimulationOptions so;
  int threads = 0;
  app.add_option("OBJECT_MESH", mesh_path, "object mesh (.obj .stl .ply .off .dae .gltf .glb), metres")
      ->required();
  app.add_option("--touches", po.exploration.touches, "touches K (0-20; the paper uses 0-5)")
      ->capture_default_str();
  app.add_option("--seed", seed, "random seed (pose, scale, camera, noise)")
      ->check(vhgrasp::cli::kNoSign)
      ->capture_default_str();
  app.add_option("--out", out_path, "write the rendered scene cloud (.pcd or .ply, frame C)");
  app.add_option("--encoding", encoding, "PCD encoding of --out: ascii, binary, binary_compressed")
      ->capture_default_str();
  app.add_option("--contacts", contacts_path,
                 "write the touches (CSV x,y,z in C; with nx,ny,nz if --contact_normals)");
  app.add_option("--truth", truth_path, "write the ground truth (mesh, scale, T_C_object) as JSON");
  app.add_flag("--json", json, "print the result as one JSON object instead of a table");
  app.add_option("--scale", lib.scale, "factor from the mesh's units to metres; 0: as stored, checked")
      ->capture_default_str();
  app.add_option("--scale_min", o.table.scale_min, "random object scale: lower bound")->capture_default_str();
  app.add_option("--scale_max", o.table.scale_max, "random object scale: upper bound")->capture_default_str();
  app.add_option("--distance_min_m", o.camera_placement.distance_min_m,
                 "camera distance to the object: lower [m]")
      ->capture_default_str();
  app.add_option("--distance_max_m", o.camera_placement.distance_max_m, "camera distance: upper [m]")
      ->capture_default_str();
  app.add_option("--elevation_min_deg", o.camera_placement.elevation_min_deg,
                 "camera elevation above the table: lower [deg]")
      ->capture_default_str();
  app.add_option("--elevation_max_deg", o.camera_placement.elevation_max_deg, "camera elevation: upper [deg]")
      ->capture_default_str();
  app.add_option("--azimuth_range_deg", o.camera_placement.azimuth_range_deg,
                 "camera azimuth around the object, uniform in +-this [deg]")
      ->capture_default_str();
  app.add_option("--noise", noise, "depth noise model: nguyen2012 or none")->capture_default_str();
  app.add_option("--quantize", o.camera.quantize, "quantize depth like the sensor's disparity (true/false)")
      ->capture_default_str();
  app.add_option("--grazing_dropout_deg", o.camera.grazing_dropout_deg,
                 "drop returns at incidence angles beyond this [deg]; >= 90: none")
      ->capture_default_str();
  app.add_option("--fingertip_radius_m", so.touch.fingertip_radius_m, "radius of the touching fingertip [m]")
      ->capture_default_str();
  app.add_flag("--contact_normals", so.keep_true_normals, "write the true contact normals into --contacts");
  app.add_flag("--use_contact_normals", po.exploration.use_contact_normals,
               "give the GPIS the true contact normals (a real robot does not know them)");
  app.add_option("--error_samples", so.error_samples,
                 "true-surface samples for the estimate's error after each touch (0: skip)")
      ->capture_default_str();
  vhgrasp::cli::AddThreadsOption(app, threads, "threads for rendering and every stage");
  const auto apply_segmentation = vhgrasp::cli::AddSegmentationOption(app, po.segmenter);
  const auto apply_free_space = vhgrasp::cli::AddOneViewOptions(app, po.segmenter);
  vhgrasp::cli::AddFreeSpaceTuningOptions(app, po.segmenter, po.exploration.gpis);
  app.add_option("--completion_noise_m", po.exploration.gpis.completion_noise_m,
                 "S3: standard deviation of the symmetry completion's points [m]")
      ->capture_default_str();
  app.add_option("--completion_points", po.segmenter.symmetry_options.max_points,
                 "S1: most symmetry-completion points (0: none)")
      ->capture_default_str();
  app.add_option("--symmetry_max_violation", po.segmenter.symmetry_options.max_violation_fraction,
                 "S1: a mirror plane is used when at most this fraction of the mirrored object points lie "
                 "in free space the camera saw")
      ->capture_default_str();
  std::string shadow = po.segmenter.free_space_shadow ? "on" : "off";
  app.add_option("--free_space_shadow", shadow,
                 "S1: a free-space point's distance to the surface is to the observed object or its shadow "
                 "(the space behind it, where its hidden side is): on; to the observed object only: off")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  if (auto code = vhgrasp::cli::Parse(app, argc, argv)) return *code;

  return vhgrasp::cli::Guard("vhgrasp-sim", vhgrasp::cli::kNoObject, [&] {
    vhgrasp::cli::RefuseOutputsOverInputs(
        {{"--out", out_path}, {"--contacts", contacts_path}, {"--truth", truth_path}}, {mesh_path});
    namespace fs = std::filesystem;
    o.camera.noise = sim::ParseDepthNoiseModel(noise);
    apply_segmentation();
    apply_free_space();
    po.segmenter.free_space_shadow = shadow == "on";
    const auto pcd_encoding = vhgrasp::io::ParsePcdEncoding(encoding);
    const auto pool = vhgrasp::cli::MakePool(threads);
    const sim::SceneSimulator simulator(o);
    // S1-S3 need no hand; the pipeline is built with the default one.
    const vhgrasp::hand::HandModel hand = vhgrasp::hand::HandModel::Load(vhgrasp::cli::HandFile("armar6"));
    const pipeline::Pipeline perception(hand, po);
    const sim::SimObject object = sim::ObjectLibrary(lib).Load(mesh_path);
    pipeline::RunArgs args;
    args.pool = pool.get();
    const pipeline::SimulatedPerception p =
        pipeline::PerceiveSimulatedScene(perception, simulator, object, seed, so, args);
    const sim::SimulatedScene& scene = p.scene;
    if (!out_path.empty()) vhgrasp::io::WriteCloud(out_path, scene.frame.cloud_C, pcd_encoding);
    if (!contacts_path.empty()) vhgrasp::io::WriteContacts(contacts_path, p.contacts_C);
    if (!truth_path.empty()) {
      vhgrasp::io::Truth truth;
      truth.mesh = fs::absolute(mesh_path);
      truth.scale = object.scale * scene.placed.scale;
      truth.T_C_object = scene.T_C_object();
      truth.table_C = scene.table_C;
      vhgrasp::io::WriteTruth(truth_path, truth);
    }
    if (json) {
      std::cout << SceneJson(object, p).dump(2) << "\n";
    } else {
      PrintTable(object, p);
    }
    if (!out_path.empty())
      std::cerr << "wrote " << out_path << " (" << scene.frame.cloud_C.size() << " points)\n";
    if (!contacts_path.empty())
      std::cerr << "wrote " << contacts_path << " (" << p.contacts_C.size() << " contacts)\n";
    if (!truth_path.empty()) std::cerr << "wrote " << truth_path << "\n";
    return vhgrasp::cli::kSuccess;
  });
}
