// vhgrasp-score: S6 with the network. Scores grasps with a trained .vgnn model on grasp-aligned voxel views
// of the GPIS fitted to an object cloud (plus touches).

#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli_common.hpp"
#include "vhgrasp/core/sampling.hpp"
#include "vhgrasp/features/voxel_view.hpp"
#include "vhgrasp/gpis/gpis.hpp"
#include "vhgrasp/io/cloud_io.hpp"
#include "vhgrasp/io/contacts_io.hpp"
#include "vhgrasp/io/grasps_io.hpp"
#include "vhgrasp/meshing/marching_cubes.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"
#include "vhgrasp/nn/network.hpp"
#include "vhgrasp/perception/normals.hpp"
#include "vhgrasp/scoring/grasp_network.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "vhgrasp-score: S6 with the network. Fits the GPIS to the object cloud (frame C, as vhgrasp-segment "
      "--out "
      "writes it) and the touches, builds each grasp's 2x32^3 voxel view (GPIS mean, distance to the closest "
      "object point or touch) and pose relative to the estimated object's volume centroid, in the axes of W "
      "when the grasps file gives T_CW (else C's), and prints the network's P_G per grasp.\n"
      "Exit codes: 0 ok, 1 usage, 2 unreadable or invalid input (model, grasps, cloud)."};
  std::string model_path;
  std::string grasps_path;
  std::string object_path;
  std::string contacts_path;
  bool json = false;
  bool exact = false;
  int reduced_points = 100;
  int threads = 0;
  app.add_option("MODEL", model_path, "trained network (.vgnn)")->required();
  app.add_option("--grasps", grasps_path, "grasps file (vhgrasp.grasps/1, frame C or W with T_CW)")
      ->required();
  app.add_option("--object", object_path, "object cloud in C (.pcd or .ply), e.g. from vhgrasp-segment --out")
      ->required();
  app.add_option("--contacts", contacts_path, "touches: CSV x,y,z[,nx,ny,nz] in C");
  app.add_option("--reduced_points", reduced_points, "visual observations for the GPIS")
      ->capture_default_str()
      ->check(CLI::Range(1, vhgrasp::gpis::Gpis::kMaxRows / 4));  // a point with its normal is 4 rows
  app.add_flag("--exact", exact,
               "evaluate the GPIS and the distances at every voxel (slow) instead of caching");
  vhgrasp::cli::AddThreadsOption(app, threads, "threads for the views and the network");
  app.add_flag("--json", json, "print {\"grasps\": [{\"index\", \"p_g\"}], ...} as JSON");
  if (auto code = vhgrasp::cli::Parse(app, argc, argv)) return *code;

  return vhgrasp::cli::Guard("vhgrasp-score", vhgrasp::cli::kBadInput, [&] {
    const vhgrasp::nn::Network net = vhgrasp::nn::Network::Load(model_path);
    vhgrasp::scoring::CheckGraspNetwork(net, model_path);
    const vhgrasp::io::GraspsFile grasps = vhgrasp::io::ReadGrasps(grasps_path);
    if (grasps.frame == "object") {
      throw vhgrasp::FormatError(grasps_path, "frame",
                                 "expected \"C\" or \"W\" (poses that go with the cloud)");
    }
    if (grasps.frame == "W" && !grasps.T_CW)
      throw vhgrasp::FormatError(grasps_path, "T_CW", "missing for frame \"W\"");
    const Eigen::Isometry3d T_CF = grasps.T_CW.value_or(Eigen::Isometry3d::Identity());  // F: W, or C
    const Eigen::Isometry3d T_FC = T_CF.inverse();
    const auto input = vhgrasp::cli::ReadCloud("vhgrasp-score", object_path);
    vhgrasp::PointCloud cloud = input.cloud;
    if (!cloud.has_normals()) cloud = vhgrasp::perception::WithEstimatedNormals(cloud, 30);
    cloud.points = (T_FC.cast<float>() * cloud.points.colwise().homogeneous()).topRows<3>();
    cloud.normals = T_FC.linear().cast<float>() * cloud.normals;
    std::vector<vhgrasp::Contact> contacts;
    if (!contacts_path.empty())
      contacts = vhgrasp::Transformed(vhgrasp::io::ReadContacts(contacts_path), T_FC);
    const auto reduced = cloud.Select(vhgrasp::FarthestPointSample(cloud.points, reduced_points));
    const vhgrasp::gpis::Model model = [&] {
      try {
        return vhgrasp::gpis::Gpis().Fit(reduced, contacts);
      } catch (const vhgrasp::InvalidArgument& e) {
        throw vhgrasp::FormatError(object_path, "", std::string("cannot fit a surface: ") + e.what());
      }
    }();
    const auto pool = vhgrasp::cli::MakePool(threads);
    const auto mesh = vhgrasp::meshing::MarchingCubes().Run(model, pool.get()).mesh;
    const Eigen::Vector3d o = vhgrasp::meshing::VolumeCentroid(mesh);
    // S6 as the pipeline runs it (scoring::NetworkScorer: the views of scoring::GraspViews, bounded batches,
    // non-finite outputs refused), on this tool's own estimate.
    std::vector<vhgrasp::Grasp> to_score;
    for (const auto& p : grasps.poses) {
      vhgrasp::Grasp g;
      g.pose_W = grasps.frame == "W" ? p : T_FC * p;  // the frame F of the fit
      to_score.push_back(g);
    }
    const int n = static_cast<int>(to_score.size());
    const vhgrasp::scoring::ScoringContext context{model, mesh, cloud, contacts, pool.get()};
    vhgrasp::features::VoxelView::Options vo = vhgrasp::scoring::GraspViews::ViewOptions();
    vo.fast = !exact;
    const vhgrasp::scoring::NetworkScorer scorer(std::make_shared<const vhgrasp::nn::Network>(net),
                                                 model_path, vo);
    const std::vector<double> p_g = scorer.Score(to_score, context);
    if (json) {
      nlohmann::ordered_json j;
      j["model"] = model_path;
      j["frame_axes"] = grasps.T_CW ? "W" : "C";
      j["object_centre"] = vhgrasp::cli::ToJson(Eigen::Vector3d(T_CF * o));
      j["grasps"] = nlohmann::ordered_json::array();
      for (int i = 0; i < n; ++i)
        j["grasps"].push_back({{"index", i}, {"p_g", p_g[static_cast<std::size_t>(i)]}});
      std::cout << j.dump(2) << "\n";
    } else {
      std::ostringstream t;
      t << "model " << model_path << " (" << vhgrasp::nn::SimdLevel() << "), " << n << " grasps, object "
        << object_path << " (" << input.cloud.size() << " points, " << contacts.size()
        << " touches), pose axes " << (grasps.T_CW ? "W" : "C") << "\n  #   P_G\n"
        << std::fixed << std::setprecision(4);
      for (int i = 0; i < n; ++i) t << std::setw(3) << i << "  " << p_g[static_cast<std::size_t>(i)] << "\n";
      std::cout << t.str();
    }
    return vhgrasp::cli::kSuccess;
  });
}
