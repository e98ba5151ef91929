// vhgrasp-plan: S1 -> S3 -> S4 -> S5 -> S6 -> S7 on a scene cloud (plus touches): ranked grasps.

#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli_common.hpp"
#include "vhgrasp/hand/hand_model.hpp"
#include "vhgrasp/io/cloud_io.hpp"
#include "vhgrasp/io/contacts_io.hpp"
#include "vhgrasp/io/file_hash.hpp"
#include "vhgrasp/io/grasps_io.hpp"
#include "vhgrasp/pipeline/pipeline.hpp"

namespace {

using vhgrasp::Grasp;

std::string Row(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  std::ostringstream o;
  o << std::fixed << std::setprecision(4) << std::showpos << T.translation().x() << " " << T.translation().y()
    << " " << T.translation().z() << "   " << std::setprecision(3) << q.w() << " " << q.x() << " " << q.y()
    << " " << q.z();
  return o.str();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "vhgrasp-plan: plans grasps for the object on the table in a scene cloud (PCD or PLY, frame C, sensor "
      "origin from VIEWPOINT), optionally with touches: S1 segmentation, S3 GPIS fusion, S4 marching cubes "
      "and "
      "the skeleton and surface planners (hand closed on the estimated mesh), S5 table/reach filter, S6 "
      "score, "
      "S7 ranking. Prints the top grasps (pose in C and in W, approach, preshape) and the stage timings.\n"
      "Exit codes: 0 ok, 1 usage, 2 unreadable or invalid input, 3 no object found, 4 no feasible grasp."};
  std::string scene_path;
  std::string contacts_path;
  std::string hand_name = "armar6";
  std::string out_path;
  std::string export_path;
  std::string method = "auto";
  std::string model_path;
  int top = 5;
  bool json = false;
  vhgrasp::pipeline::Pipeline::Options o;
  vhgrasp::pipeline::RunArgs args;
  app.add_option("SCENE", scene_path, "scene cloud (.pcd or .ply)")->required();
  app.add_option("--contacts", contacts_path, "touches: CSV x,y,z[,nx,ny,nz] in the cloud's frame C");
  app.add_option("--hand", hand_name, vhgrasp::cli::HandOptionHelp())->capture_default_str();
  app.add_option("--top", top, "grasps printed (and exported)")->capture_default_str();
  app.add_flag("--json", json, "print the grasps file (design §6) instead of a table");
  bool quiet = false;
  app.add_flag("--quiet", quiet, "no stage lines on stderr");
  app.add_option("--out", out_path, "write the grasps file (vhgrasp.grasps/1, frame C, every grasp)");
  app.add_option(
      "--export", export_path,
      "write a .glb: the cloud, the estimated mesh coloured by GP variance, the hand at the top grasps "
      "(best in green)");
  app.add_option("--seed", args.seed, "seed of the surface planner's samples")
      ->check(vhgrasp::cli::kNoSign)
      ->capture_default_str();
  int threads = 0;
  vhgrasp::cli::AddThreadsOption(app, threads, "threads for every stage");
  const vhgrasp::cli::SegmenterOptions s1(app, o.segmenter);
  const auto apply_free_space = vhgrasp::cli::AddOneViewOptions(app, o.segmenter);
  vhgrasp::cli::AddFreeSpaceTuningOptions(app, o.segmenter, o.exploration.gpis);
  vhgrasp::cli::AddSecondLookOptions(app, o);
  app.add_option("--method", method,
                 "S6 scoring: dnn (the network, P_G), baseline (the planner's epsilon on the estimate), or "
                 "auto: dnn when the hand has a model (models/HAND.vgnn, or --model), else baseline")
      ->check(CLI::IsMember({"auto", "dnn", "baseline"}))
      ->capture_default_str();
  app.add_option("--model", model_path, "S6's network (.vgnn) instead of the hand's shipped model");
  const auto apply_planners = vhgrasp::cli::AddPlannerOptions(app, o);
  if (auto code = vhgrasp::cli::Parse(app, argc, argv)) return *code;

  return vhgrasp::cli::Guard("vhgrasp-plan", vhgrasp::cli::kNoObject, [&] {
    vhgrasp::cli::RefuseOutputsOverInputs({{"--out", out_path}, {"--export", export_path}},
                                          {scene_path, contacts_path, model_path});
    s1.Apply();
    apply_free_space();
    apply_planners();
    if (top < 1) throw vhgrasp::InvalidArgument("--top must be >= 1");
    const auto pool = vhgrasp::cli::MakePool(threads);
    args.pool = pool.get();
    if (!quiet)
      args.progress = [](std::string_view stage) { std::cerr << "vhgrasp-plan: " << stage << "\n"; };
    const std::filesystem::path hand_file = vhgrasp::cli::HandFile(hand_name);
    const vhgrasp::hand::HandModel hand = vhgrasp::hand::HandModel::Load(hand_file);
    std::optional<std::filesystem::path> model_file;
    if (!model_path.empty())
      model_file = model_path;
    else if (method != "baseline")
      model_file = vhgrasp::cli::ShippedModel(hand.name());
    if (method == "dnn" && !model_file)
      throw vhgrasp::InvalidArgument("--method dnn: the hand '" + hand.name() +
                                     "' has no shipped model (models/" + hand.name() +
                                     ".vgnn); give --model");
    if (method != "baseline" && model_file) {
      o.method = vhgrasp::scoring::Method::kNetwork;
      o.model =
          vhgrasp::cli::LoadModel("vhgrasp-plan", *model_file, hand, vhgrasp::io::Sha256OfFile(hand_file));
    } else {
      o.method = vhgrasp::scoring::Method::kBaseline;
      if (method == "auto" && !quiet)
        std::cerr << "vhgrasp-plan: note: no S6 model for the hand '" << hand.name() << "' (models/"
                  << hand.name() << ".vgnn): scoring with the baseline\n";
    }
    const vhgrasp::pipeline::Pipeline pipeline(hand, o);
    const auto input = vhgrasp::cli::ReadCloud("vhgrasp-plan", scene_path);
    if (!contacts_path.empty()) args.contacts_C = vhgrasp::io::ReadContacts(contacts_path);
    const vhgrasp::pipeline::PlanResult r = pipeline.Run(input.cloud, args);

    vhgrasp::io::GraspsDocument doc;
    doc.hand = hand.name();
    doc.scorer = std::string(vhgrasp::scoring::ToString(o.method));
    doc.T_CW = r.scene.T_CW;
    doc.grasps_W = r.grasps;
    doc.timings = r.timings;
    doc.report = r.Report();
    if (!out_path.empty()) {
      vhgrasp::io::WriteGrasps(out_path, doc);
      std::cerr << "wrote " << out_path << " (" << r.grasps.size() << " grasps, frame C)\n";
    }
    if (!export_path.empty()) {
      vhgrasp::pipeline::ExportPlanGlb(export_path, input.cloud, r, hand, top);
      std::cerr << "wrote " << export_path << "\n";
    }
    if (r.grasps.empty()) {
      std::cerr << "vhgrasp-plan: " << r.NoGraspExplanation() << "\n";
      return vhgrasp::cli::kNoGrasp;
    }
    if (json) {
      vhgrasp::io::GraspsDocument shown = doc;
      if (static_cast<int>(shown.grasps_W.size()) > top) shown.grasps_W.resize(static_cast<std::size_t>(top));
      std::cout << vhgrasp::io::FormatGrasps(shown);
      return vhgrasp::cli::kSuccess;
    }
    std::ostringstream t;
    t << "scene " << scene_path << " (" << input.cloud.size() << " points), hand " << hand.name()
      << ", scorer " << doc.scorer
      << (o.method == vhgrasp::scoring::Method::kNetwork ? " (score: the network's P_G)"
                                                         : " (score: epsilon)")
      << ", " << r.grasps.size() << " feasible grasps (" << r.skeleton.grasps.size() << " skeleton, "
      << r.surface.grasps.size() << " surface planned; " << r.filter.dropped() << " dropped by S5)\n";
    t << "rank  score    planner   preshape   position_C (m)              quaternion_wxyz_C          "
         "position_W (m)              quaternion_wxyz_W          approach_C\n";
    for (int i = 0; i < std::min<int>(top, static_cast<int>(r.grasps.size())); ++i) {
      const Grasp& g = r.grasps[static_cast<std::size_t>(i)];
      const Eigen::Isometry3d C = r.scene.T_CW * g.pose_W;
      const Eigen::Vector3d a = C.linear().col(2);
      t << std::setw(4) << i + 1 << "  " << std::fixed << std::setprecision(4) << g.score << "  " << std::left
        << std::setw(9) << g.planner << " " << std::setw(10) << g.preshape << std::right << " " << Row(C)
        << "   " << Row(g.pose_W) << "   " << std::setprecision(3) << std::showpos << a.x() << " " << a.y()
        << " " << a.z() << std::noshowpos << "\n";
    }
    t << vhgrasp::cli::TimingsLine(r.timings) << "\n";
    for (const auto& n : r.notes) t << "note: " << n << "\n";
    std::cout << t.str();
    return vhgrasp::cli::kSuccess;
  });
}
