// vhgrasp-quality: ground truth of grasps on a known mesh — closing, contacts, force closure, ε and P_G.

#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>

#include "cli_common.hpp"
#include "progress.hpp"
#include "vhgrasp/hand/hand_model.hpp"
#include "vhgrasp/io/grasps_io.hpp"
#include "vhgrasp/io/mesh_io.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"
#include "vhgrasp/quality/grasp_quality.hpp"
#include "vhgrasp/sim/object_library.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "vhgrasp-quality: for each grasp of a grasps file (design §6; only 'frame' and each grasp's 'pose' are "
      "read), "
      "closes the hand on OBJECT_MESH and prints its contacts, force closure, epsilon (Ferrari-Canny, about "
      "the "
      "mesh's volume centroid) and P_G (the fraction of perturbed grasps in force closure). Without --truth "
      "the poses "
      "are in the mesh's own frame ('frame': 'object'); with it they are in the camera frame C (or W with "
      "T_CW) and "
      "are mapped onto the mesh, scaled as the truth says.\nExit codes: 0 ok, 1 usage, 2 unreadable or "
      "invalid input."};
  std::string mesh_path;
  std::string grasps_path;
  std::string truth_path;
  std::string hand_name = "armar6";
  bool json = false;
  vhgrasp::quality::GraspEvaluator::Options o;
  app.add_option(
      "OBJECT_MESH", mesh_path,
      "the object's mesh (any format assimp reads), in metres; with --truth it may be left out (the "
      "truth's 'mesh' is used) and must otherwise be the file the truth names");
  app.add_option("--grasps", grasps_path, "grasps JSON (vhgrasp.grasps/1)")->required();
  app.add_option("--truth", truth_path,
                 "ground truth of a simulated scene (vhgrasp.truth/1): poses are then in C");
  app.add_option("--hand", hand_name, vhgrasp::cli::HandOptionHelp())->capture_default_str();
  app.add_option("--perturbations", o.perturbations, "perturbed grasps for P_G")->capture_default_str();
  app.add_option("--position_range_m", o.position_range_m, "perturbation of the position, per axis [m]")
      ->capture_default_str();
  app.add_option(
         "--rotation_range_deg,--rotation_deg", o.rotation_range_deg,
         "perturbation of the rotation about the contacts' centroid, per axis [deg]; 0: position only, "
         "as in the paper")
      ->capture_default_str();
  app.add_option("--seed", o.seed, "seed of the perturbations")
      ->check(vhgrasp::cli::kNoSign)
      ->capture_default_str();
  int threads = 0;
  vhgrasp::cli::AddThreadsOption(app, threads, "threads over the perturbations");
  app.add_flag("--json", json, "print {\"table\": true|false, \"grasps\": [...]} as JSON");
  bool quiet = false;
  app.add_flag("--quiet", quiet, "no progress on stderr");
  std::size_t top = 0;
  app.add_option("--top", top, "score only the first K grasps of the file (its best, for a plan); 0: all")
      ->check(vhgrasp::cli::kNoSign)
      ->capture_default_str();
  std::string table_mode = "on";
  app.add_option(
         "--table", table_mode,
         "with --truth: execute against the truth's table plane (table_C, written by vhgrasp-sim) when "
         "it has one, as vhgrasp-eval's ground truth does: the guarded approach stops at it, the closing "
         "keeps the hand above it (the hand file's wrist_lift_m lets it rise); off: no obstacle")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  std::string export_path;
  app.add_option(
      "--export", export_path,
      "write a .glb with the mesh and the closed hand at every grasp (green: force closure, red: not, "
      "orange: starts in collision) and the contacts");
  if (auto code = vhgrasp::cli::Parse(app, argc, argv)) return *code;

  return vhgrasp::cli::Guard("vhgrasp-quality", vhgrasp::cli::kBadInput, [&] {
    vhgrasp::cli::RefuseOutputsOverInputs({{"--export", export_path}}, {mesh_path, grasps_path, truth_path});
    const vhgrasp::hand::HandModel hand = vhgrasp::hand::HandModel::Load(vhgrasp::cli::HandFile(hand_name));
    std::optional<vhgrasp::io::Truth> truth;
    if (!truth_path.empty()) {
      truth = vhgrasp::io::ReadTruth(truth_path);
      std::error_code ec;
      if (mesh_path.empty()) {
        mesh_path = truth->mesh.string();
      } else if (!std::filesystem::equivalent(mesh_path, truth->mesh, ec)) {
        throw vhgrasp::FormatError(truth_path, "mesh",
                                   "names " + truth->mesh.string() + ", not the OBJECT_MESH given (" +
                                       mesh_path + "): P_G would be scored on another object");
      }
    } else if (mesh_path.empty()) {
      throw vhgrasp::InvalidArgument("OBJECT_MESH is required without --truth");
    }
    // The true object as vhgrasp-sim and vhgrasp-eval load it (sim::ObjectLibrary: seams welded, degenerate
    // faces dropped, faces turned outward), scaled as the truth says; without a truth the mesh is in metres.
    vhgrasp::sim::ObjectLibrary::Options library;
    library.scale = truth ? truth->scale : 1.0;
    vhgrasp::TriangleMesh mesh = vhgrasp::sim::ObjectLibrary(library).Load(mesh_path).mesh;
    vhgrasp::io::GraspsFile grasps = vhgrasp::io::ReadGrasps(grasps_path);
    if (top > 0 && grasps.poses.size() > top) {
      grasps.poses.resize(top);
      grasps.preshapes.resize(top);
    }
    // Map every pose into the mesh's frame (scaled as the truth says).
    Eigen::Isometry3d T_object_frame = Eigen::Isometry3d::Identity();
    std::optional<Eigen::Vector4d> table_plane;  // in the mesh's frame
    if (truth) {
      if (grasps.frame == "object") {
        throw vhgrasp::FormatError(grasps_path, "frame", "poses in the object frame need no --truth");
      }
      Eigen::Isometry3d T_C_frame = Eigen::Isometry3d::Identity();
      if (grasps.frame == "W") {
        if (!grasps.T_CW)
          throw vhgrasp::FormatError(grasps_path, "T_CW", "missing: frame \"W\" with --truth needs it");
        T_C_frame = *grasps.T_CW;
      }
      T_object_frame = truth->T_C_object.inverse() * T_C_frame;
      if (truth->table_C && table_mode == "on") {
        // The plane in the mesh's frame: p_C = T_C_object · p, so n·p_C + d = 0 ⇔ (Rᵀn)·p + (n·t + d) = 0.
        const Eigen::Vector3d n_C = truth->table_C->head<3>();
        const Eigen::Vector3d n = truth->T_C_object.linear().transpose() * n_C;
        table_plane = Eigen::Vector4d(n.x(), n.y(), n.z(),
                                      (*truth->table_C)(3) + n_C.dot(truth->T_C_object.translation()));
      }
    } else if (grasps.frame != "object") {
      throw vhgrasp::FormatError(
          grasps_path, "frame",
          "poses in frame \"" + grasps.frame + "\" need --truth to map them onto the mesh");
    }
    // ε is taken about the volume centroid and the inside test needs a solid: a sheet or a speck is no
    // object.
    const double volume_m3 = vhgrasp::meshing::SignedVolume(mesh);
    if (!(volume_m3 > 1e-9)) {
      throw vhgrasp::FormatError(mesh_path, "",
                                 "the mesh encloses no volume (signed volume " +
                                     vhgrasp::FormatValue(volume_m3) +
                                     " m³, at most 1 mm³: open, flat, or not in metres): "
                                     "the grasp quality needs a closed object mesh");
    }
    const vhgrasp::meshing::CollisionMesh object(mesh);
    const Eigen::Vector3d centre = vhgrasp::meshing::VolumeCentroid(mesh);
    const double lambda = vhgrasp::quality::TorqueScale(mesh, centre);
    // One evaluator per preshape: each grasp closes from its own (design §6 `preshape`; "open" without one).
    o.Validate();  // an option error is a usage error (exit 1), not the grasps file's
    const auto pool = vhgrasp::cli::MakePool(threads);
    std::map<std::string, vhgrasp::quality::GraspEvaluator> evaluators;
    for (std::size_t i = 0; i < grasps.preshapes.size(); ++i) {
      const std::string& p = grasps.preshapes[i];
      if (evaluators.count(p)) continue;
      try {
        hand.Preshape(p);
      } catch (const vhgrasp::InvalidArgument& e) {
        throw vhgrasp::FormatError(grasps_path, "grasps[" + std::to_string(i) + "].preshape", e.what());
      }
      vhgrasp::quality::GraspEvaluator::Options po = o;
      po.preshape = p;
      evaluators.emplace(p, vhgrasp::quality::GraspEvaluator(hand, object, centre, lambda, po));
    }

    vhgrasp::cli::Progress bar("vhgrasp-quality", "grasps", quiet, 5.0);
    vhgrasp::io::SceneExport scene;
    scene.AddMesh("object", mesh, Eigen::Vector4f(0.7F, 0.7F, 0.7F, 1.0F));
    nlohmann::ordered_json out;
    out["table"] = table_plane.has_value();  // whether the executions had the truth's table in place
    out["grasps"] = nlohmann::ordered_json::array();
    std::ostringstream table;
    table << std::fixed << std::setprecision(4);
    table << "hand " << hand.name() << " (mu " << hand.friction().mu << ", "
          << vhgrasp::ToString(hand.friction().model) << "), object " << mesh_path << " (" << mesh.num_faces()
          << " faces), " << grasps.poses.size() << " grasps"
          << (table_plane ? ", executed on the truth's table" : ", no table") << "\n";
    table
        << "  #  preshape   contacts  closed  epsilon    P_G    stop        approach_m  start_in_collision\n";
    for (std::size_t i = 0; i < grasps.poses.size(); ++i) {
      const Eigen::Isometry3d T_object_tcp = T_object_frame * grasps.poses[i];
      const auto q = evaluators.at(grasps.preshapes[i]).Evaluate(T_object_tcp, table_plane, pool.get());
      if (!export_path.empty()) {
        vhgrasp::TriangleMesh closed = hand.GeometryMesh(q.closing.joint_values);
        // Where the execution closed the hand (after the guarded approach).
        const Eigen::Isometry3d T_object_base = q.closing.T_object_tcp * hand.tcp().inverse();
        closed.vertices =
            (T_object_base.cast<float>() * closed.vertices.colwise().homogeneous()).topRows<3>();
        const Eigen::Vector4f colour = q.closing.starts_in_collision ? Eigen::Vector4f(1.0F, 0.6F, 0.0F, 0.6F)
                                       : q.force_closure             ? Eigen::Vector4f(0.1F, 0.8F, 0.2F, 0.6F)
                                                         : Eigen::Vector4f(0.9F, 0.1F, 0.1F, 0.6F);
        scene.AddMesh("hand " + std::to_string(i), closed, colour);
        if (!q.closing.contacts.empty()) {
          vhgrasp::PointCloud contacts;
          contacts.points.resize(3, static_cast<Eigen::Index>(q.closing.contacts.size()));
          for (std::size_t k = 0; k < q.closing.contacts.size(); ++k) {
            contacts.points.col(static_cast<Eigen::Index>(k)) = q.closing.contacts[k].point.cast<float>();
          }
          scene.AddPoints("contacts " + std::to_string(i), contacts, Eigen::Vector4f(0.0F, 0.2F, 1.0F, 1.0F));
        }
      }
      nlohmann::ordered_json g;
      g["contacts"] = nlohmann::ordered_json::array();
      for (const auto& c : q.closing.contacts) {
        g["contacts"].push_back({{"point", vhgrasp::cli::ToJson(c.point)},
                                 {"normal", vhgrasp::cli::ToJson(*c.normal)},
                                 {"link", c.link}});
      }
      g["contact_count"] = q.closing.contacts.size();
      g["force_closure"] = q.force_closure;
      g["epsilon"] = q.epsilon;
      g["p_g"] = q.p_g;
      g["starts_in_collision"] = q.closing.starts_in_collision;
      g["stop_reason"] = std::string(vhgrasp::quality::ToString(q.stop));
      g["approach_distance_m"] = q.approach_distance_m;
      g["preshape"] = grasps.preshapes[i];
      g["mu"] = hand.friction().mu;
      g["contact_model"] = std::string(vhgrasp::ToString(hand.friction().model));
      out["grasps"].push_back(g);
      table << std::setw(3) << i << "  " << std::left << std::setw(10) << grasps.preshapes[i] << std::right
            << std::setw(8) << q.closing.contacts.size() << std::setw(8) << (q.force_closure ? "yes" : "no")
            << "  " << q.epsilon << "  " << std::setprecision(3) << q.p_g << "  " << std::left
            << std::setw(11) << vhgrasp::quality::ToString(q.stop) << std::right << std::setprecision(4)
            << std::setw(8) << q.approach_distance_m << "  " << (q.closing.starts_in_collision ? "yes" : "no")
            << "\n";
      bar.Update(static_cast<long long>(i + 1), static_cast<long long>(grasps.poses.size()));
    }
    std::cout << (json ? out.dump(2) + "\n" : table.str());
    if (!export_path.empty()) {
      scene.WriteGlb(export_path);
      std::cerr << "wrote " << export_path << "\n";
    }
    return vhgrasp::cli::kSuccess;
  });
}
