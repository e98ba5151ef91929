// vhgrasp-fuse: S3 + S4. Fits a GPIS to an object cloud (plus touches) and meshes its 0-level set.

#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli_common.hpp"
#include "vhgrasp/core/sampling.hpp"
#include "vhgrasp/exploration/touch_planner.hpp"
#include "vhgrasp/gpis/gpis.hpp"
#include "vhgrasp/io/cloud_io.hpp"
#include "vhgrasp/io/contacts_io.hpp"
#include "vhgrasp/io/mesh_io.hpp"
#include "vhgrasp/meshing/marching_cubes.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"
#include "vhgrasp/perception/normals.hpp"
#include "vhgrasp/pipeline/pipeline.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "vhgrasp-fuse: S3 fusion and S4 surface. Reads an object cloud with outward normals (as "
      "vhgrasp-segment --out "
      "writes it; normals are estimated, facing the VIEWPOINT, when it has none), reduces it to "
      "--reduced_points "
      "evenly spread observations, adds the touches of --contacts (same frame), fits a Gaussian Process "
      "Implicit "
      "Surface (f > 0 inside) and meshes f = 0 by marching cubes, with the GP variance per vertex.\n"
      "With --scene SCENE instead of OBJECT it runs S1 on the whole scene first (the S1 options as in "
      "vhgrasp-segment) and the estimate is the pipeline's: bounded by the table and, with --free_space on, "
      "by the empty space the camera saw, and with --symmetry on completed by the seen side's mirror image "
      "about the symmetry planes that space allows; the mesh is cut at the table. Everything stays in the "
      "cloud's frame.\n"
      "Exit codes: 0 ok, 1 usage, 2 unreadable or invalid input (or no closed surface), 3 no object "
      "(--scene)."};
  std::string cloud_path;
  std::string contacts_path;
  std::string mesh_path;
  std::string kernel = "thin_plate";
  bool json = false;
  bool full_grid = false;
  std::string scene_path;
  vhgrasp::pipeline::Pipeline::Options po;  // S1 (with --scene) and the counts both paths share
  vhgrasp::gpis::Gpis::Options& g = po.exploration.gpis;
  vhgrasp::meshing::MarchingCubes::Options& m = po.meshing;
  auto* object_option =
      app.add_option("OBJECT", cloud_path, "object cloud (.pcd or .ply), e.g. from vhgrasp-segment --out");
  auto* scene_option =
      app.add_option("--scene", scene_path, "a whole scene cloud instead of OBJECT: S1 first");
  object_option->excludes(scene_option);
  scene_option->excludes(object_option);
  const vhgrasp::cli::SegmenterOptions s1(app, po.segmenter);  // --reduced_points, --normal_neighbors too
  const auto apply_free_space = vhgrasp::cli::AddOneViewOptions(app, po.segmenter);
  vhgrasp::cli::AddFreeSpaceTuningOptions(app, po.segmenter, g);
  app.add_option("--contacts", contacts_path, "touches: CSV x,y,z[,nx,ny,nz] in the cloud's frame");
  app.add_option("--mesh", mesh_path, "write the mesh (.ply with a 'variance' vertex property, or .glb)");
  app.add_flag("--json", json, "print the result as one JSON object");
  app.add_option("--kernel", kernel, "thin_plate, se or matern52")->capture_default_str();
  app.add_option("--length_scale_m", g.length_scale_m, "l of se / matern52 [m]; 0: half the object radius")
      ->capture_default_str();
  app.add_option("--signal_variance", g.signal_variance, "sigma^2 of se / matern52")->capture_default_str();
  app.add_option("--thin_plate_radius_m", g.thin_plate_radius_m, "thin-plate R [m]; 0: the served diameter")
      ->capture_default_str();
  app.add_option("--served_margin_m", g.served_margin_m, "the GP serves object radius + this [m]")
      ->capture_default_str();
  app.add_option("--gradient_slope", g.gradient_slope, "s in grad f = -s n [1/m]; 0: automatic")
      ->capture_default_str();
  app.add_option("--visual_noise_m", g.visual_noise_m, "visual point noise, standard deviation [m]")
      ->capture_default_str();
  app.add_option("--visual_normal_noise_rad", g.visual_normal_noise_rad, "visual normal noise [rad]")
      ->capture_default_str();
  app.add_option("--tactile_noise_m", g.tactile_noise_m, "touch position noise [m]")->capture_default_str();
  app.add_option("--tactile_normal_noise_rad", g.tactile_normal_noise_rad, "touch normal noise [rad]")
      ->capture_default_str();
  app.add_option("--outside_noise", g.outside_noise, "outside point value noise, standard deviation")
      ->capture_default_str();
  app.add_option("--outside_points", g.outside_points, "outside points (value -1) on a sphere")
      ->capture_default_str();
  app.add_option("--outside_radius_factor", g.outside_radius_factor, "their sphere, in object radii")
      ->capture_default_str();
  app.add_flag("--inside_point", g.inside_point, "add an inside point (+1) at the centroid");
  app.add_flag(
      "--fit_hyperparameters", g.fit_hyperparameters,
      "maximize the log marginal likelihood over l, sigma^2 and a noise scale (thin plate: noise only)");
  app.add_option("--resolution_m", m.resolution_m, "marching-cubes grid spacing [m]")->capture_default_str();
  app.add_option("--margin_m", m.margin_m, "grid margin around the object [m]; 0: automatic")
      ->capture_default_str();
  app.add_flag("--full_grid", full_grid, "evaluate every grid vertex instead of tracking the surface (slow)");
  int threads = 0;
  vhgrasp::cli::AddThreadsOption(app, threads, "threads for the GP evaluations");
  int touch_targets = 0;
  app.add_option("--touch_targets", touch_targets,
                 "also list the K best places to touch next (S2: highest GP variance on the side the sensor, "
                 "at the cloud's VIEWPOINT, did not see; approach = the negative estimated normal), in C")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  if (auto code = vhgrasp::cli::Parse(app, argc, argv)) return *code;

  return vhgrasp::cli::Guard("vhgrasp-fuse", vhgrasp::cli::kNoObject, [&] {
    vhgrasp::cli::RefuseOutputsOverInputs({{"--mesh", mesh_path}}, {cloud_path, scene_path, contacts_path});
    if (cloud_path.empty() && scene_path.empty())
      throw vhgrasp::InvalidArgument("give OBJECT or --scene SCENE");
    g.kernel = vhgrasp::gpis::ParseKernelType(kernel);
    m.track_surface = !full_grid;
    const auto pool = vhgrasp::cli::MakePool(threads);
    s1.Apply();
    apply_free_space();
    po.segmenter.Validate();  // the shared counts (--reduced_points, --normal_neighbors) are S1's options
    m.Validate();             // --resolution_m and the grid's options: usage errors before any work
    const vhgrasp::gpis::Gpis gpis(
        g);  // validates the GPIS options first: a bad one is a usage error (exit 1)
    const std::string& source = scene_path.empty() ? cloud_path : scene_path;
    const auto input = vhgrasp::cli::ReadCloud("vhgrasp-fuse", source);
    std::vector<vhgrasp::Contact> contacts;  // in C, the cloud's frame
    if (!contacts_path.empty()) contacts = vhgrasp::io::ReadContacts(contacts_path);

    // What both paths give, in C: the fit (in its own frame F: C, or S1's W with --scene), its mesh, the
    // observed cloud the touch planner avoids, the sensor and the table.
    std::optional<vhgrasp::gpis::Model> model;
    Eigen::Isometry3d T_CF = Eigen::Isometry3d::Identity();
    vhgrasp::PointCloud observed_F;
    std::vector<vhgrasp::Contact> contacts_F = contacts;
    std::optional<Eigen::Vector4d> table_F;
    bool estimated = false;
    std::string scene_report;
    nlohmann::ordered_json scene_json;  // with --scene: what S1 used and found
    if (scene_path.empty()) {
      vhgrasp::PointCloud cloud = input.cloud;
      estimated = !cloud.has_normals();
      if (estimated) cloud = vhgrasp::perception::WithEstimatedNormals(cloud, po.segmenter.normal_neighbors);
      if (estimated && cloud.empty() && !input.cloud.empty()) {
        throw vhgrasp::FormatError(
            cloud_path, "",
            std::to_string(input.cloud.size()) +
                " point(s) and none with an estimable normal (a normal needs 3 or more "
                "neighbours that are not collinear): give more points, or normals");
      }
      const auto reduced =
          cloud.Select(vhgrasp::FarthestPointSample(cloud.points, po.segmenter.reduced_points));
      // Observations that cannot make a surface are a defect of the input files, not of the command line.
      try {
        model.emplace(gpis.Fit(reduced, contacts));
      } catch (const vhgrasp::InvalidArgument& e) {
        throw vhgrasp::FormatError(cloud_path, "", std::string("cannot fit a surface: ") + e.what());
      }
      observed_F = input.cloud;
    } else {
      // S1 then S3 with no touches: the pipeline's own estimate (one chain of the stages).
      po.exploration.touches = 0;
      vhgrasp::pipeline::RunArgs args;
      args.contacts_C = contacts;
      args.pool = pool.get();
      const auto hand = vhgrasp::hand::HandModel::Load(vhgrasp::cli::HandFile("armar6"));  // S1–S3 use none
      vhgrasp::pipeline::Estimate e = vhgrasp::pipeline::Pipeline(hand, po).Perceive(input.cloud, args);
      model = std::move(e.exploration.model);
      T_CF = e.scene.T_CW;
      observed_F = e.scene.object_W;
      contacts_F = e.contacts_W;
      table_F = Eigen::Vector4d(0, 0, 1, 0);
      m.solid_above = table_F;  // the mesh is cut at the table, as S4 does
      scene_report = e.scene.Report();
      scene_json = {{"free_space", po.segmenter.free_space_points > 0 ? "on" : "off"},
                    {"symmetry", po.segmenter.symmetry ? "on" : "off"},
                    {"chosen_cluster", e.scene.chosen_cluster},
                    {"clusters", e.scene.clusters.size()},
                    {"T_CW", vhgrasp::cli::ToJson(e.scene.T_CW)},
                    {"notes", e.scene.notes}};
    }
    const vhgrasp::meshing::MarchingCubes marching(m);
    const auto meshed = marching.Run(*model, pool.get());
    vhgrasp::TriangleMesh mesh = meshed.mesh;  // in F until it is written
    if (mesh.num_faces() == 0) {               // nothing to write or to grasp: an error, as --help says
      throw vhgrasp::FormatError(
          source, "",
          "the estimate has no surface on a grid of " + vhgrasp::FormatValue(m.resolution_m) +
              " m cells (the observations span " + vhgrasp::FormatValue(2.0 * model->object_radius_m()) +
              " m): lower --resolution_m");
    }
    std::vector<vhgrasp::exploration::TouchTarget> targets;
    if (touch_targets > 0) {
      vhgrasp::exploration::TouchPlanner::Options t;
      t.max_targets = touch_targets;
      const Eigen::Vector3d sensor_F = T_CF.inverse() * input.cloud.sensor_origin.cast<double>();
      targets =
          vhgrasp::exploration::TouchPlanner(t).Plan(*model, mesh, observed_F, contacts_F, sensor_F, table_F);
      for (auto& target : targets) {
        target.point = T_CF * target.point;
        target.approach = T_CF.linear() * target.approach;
      }
    }
    mesh.vertices = (T_CF.cast<float>() * mesh.vertices.colwise().homogeneous()).topRows<3>();
    if (!mesh_path.empty()) vhgrasp::io::WriteMesh(mesh_path, mesh);
    const auto& r = model->report();
    const bool watertight = vhgrasp::meshing::IsWatertight(mesh);
    const double area = vhgrasp::meshing::Area(mesh);
    const double volume = vhgrasp::meshing::SignedVolume(mesh);
    vhgrasp::Timings timings;
    timings.Add("fit", r.fit_ms);
    for (const auto& [name, ms] : meshed.timings.entries()) timings.Add("mesh_" + name, ms);

    if (json) {
      nlohmann::ordered_json j;
      if (!scene_json.is_null()) j["scene"] = scene_json;
      j["observations"] = {{"visual_points", r.visual_points},
                           {"visual_normals", r.visual_normals},
                           {"normals_estimated", estimated},
                           {"tactile_points", r.tactile_points},
                           {"tactile_normals", r.tactile_normals},
                           {"outside_points", r.outside_points},
                           {"inside_points", r.inside_points},
                           {"free_space_points", r.free_space_points},
                           {"completion_points", r.completion_points},
                           {"merged", r.merged},
                           {"rows", r.rows}};
      j["kernel"] = std::string(vhgrasp::gpis::ToString(r.kernel));
      j["hyperparameters"] = {{"kernel_length_m", r.kernel_length_m},
                              {"signal_variance", r.signal_variance},
                              {"gradient_slope_per_m", r.gradient_slope},
                              {"served_radius_m", r.served_radius_m},
                              {"visual_noise_m", g.visual_noise_m},
                              {"visual_normal_noise_rad", g.visual_normal_noise_rad},
                              {"tactile_noise_m", g.tactile_noise_m},
                              {"tactile_normal_noise_rad", g.tactile_normal_noise_rad},
                              {"outside_noise", g.outside_noise},
                              {"jitter", r.jitter}};
      j["timings_ms"] = vhgrasp::cli::ToJson(timings);
      j["mesh"] = {{"vertices", mesh.num_vertices()}, {"faces", mesh.num_faces()}, {"watertight", watertight},
                   {"components", meshed.components}, {"area_m2", area},           {"volume_m3", volume}};
      if (touch_targets > 0) {
        j["touch_targets"] = nlohmann::ordered_json::array();
        for (const auto& t : targets) {
          j["touch_targets"].push_back({{"point", vhgrasp::cli::ToJson(t.point)},
                                        {"approach", vhgrasp::cli::ToJson(t.approach)},
                                        {"variance", t.variance}});
        }
      }
      std::cout << j.dump(2) << "\n";
    } else {
      std::ostringstream o;
      o << std::setprecision(4);
      if (!scene_report.empty()) o << "S1            " << scene_report << "\n";
      o << "object        " << source << " (" << input.cloud.size() << " points"
        << (estimated ? ", normals estimated" : "") << ")\n"
        << "observations  " << r.visual_points << " visual (" << r.visual_normals << " normals), "
        << r.tactile_points << " tactile (" << r.tactile_normals << " normals), " << r.outside_points
        << " outside, " << r.inside_points << " inside, " << r.free_space_points << " free space, "
        << r.completion_points << " completion, " << r.merged << " merged; " << r.rows << " rows\n"
        << "kernel        " << vhgrasp::gpis::ToString(r.kernel) << ", "
        << (r.kernel == vhgrasp::gpis::KernelType::kThinPlate ? "R = " : "l = ") << r.kernel_length_m
        << " m, signal variance " << r.signal_variance << ", slope s = " << r.gradient_slope
        << "/m, served radius " << r.served_radius_m << " m, noise scale " << r.noise_scale << ", log ML "
        << r.log_marginal_likelihood << (g.fit_hyperparameters ? " (fitted)" : "") << ", jitter " << r.jitter
        << "\n"
        << "mesh          " << mesh.num_vertices() << " vertices, " << mesh.num_faces() << " faces, "
        << meshed.components << " component(s), watertight " << (watertight ? "yes" : "no") << ", area "
        << area << " m^2, volume " << volume << " m^3\n"
        << vhgrasp::cli::TimingsLine(timings) << "\n";
      for (std::size_t i = 0; i < targets.size(); ++i) {
        const auto& t = targets[i];
        o << std::setprecision(4) << "touch target  " << i + 1 << ": point (" << t.point.x() << ", "
          << t.point.y() << ", " << t.point.z() << ") m, approach (" << t.approach.x() << ", "
          << t.approach.y() << ", " << t.approach.z() << "), variance " << std::setprecision(6) << t.variance
          << "\n";
      }
      std::cout << o.str();
    }
    if (!mesh_path.empty()) std::cerr << "wrote " << mesh_path << "\n";
    return vhgrasp::cli::kSuccess;
  });
}
