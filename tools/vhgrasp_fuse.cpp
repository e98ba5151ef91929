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

int main(int argc, char** argv) {
  CLI::App app{
      "vhgrasp-fuse: S3 fusion and S4 surface. Reads an object cloud with outward normals (as "
      "vhgrasp-segment --out "
      "writes it; normals are estimated, facing the VIEWPOINT, when it has none), reduces it to "
      "--reduced_points "
      "evenly spread observations, adds the touches of --contacts (same frame), fits a Gaussian Process "
      "Implicit "
      "Surface (f > 0 inside) and meshes f = 0 by marching cubes, with the GP variance per vertex.\n"
      "Exit codes: 0 ok, 1 usage, 2 unreadable or invalid input (or no closed surface)."};
  std::string cloud_path;
  std::string contacts_path;
  std::string mesh_path;
  std::string kernel = "thin_plate";
  bool json = false;
  bool full_grid = false;
  int reduced_points = 100;
  int normal_neighbors = 30;
  vhgrasp::gpis::Gpis::Options g;
  vhgrasp::meshing::MarchingCubes::Options m;
  app.add_option("OBJECT", cloud_path, "object cloud (.pcd or .ply), e.g. from vhgrasp-segment --out")
      ->required();
  app.add_option("--contacts", contacts_path, "touches: CSV x,y,z[,nx,ny,nz] in the cloud's frame");
  app.add_option("--mesh", mesh_path, "write the mesh (.ply with a 'variance' vertex property, or .glb)");
  app.add_flag("--json", json, "print the result as one JSON object");
  app.add_option("--kernel", kernel, "thin_plate, se or matern52")->capture_default_str();
  app.add_option("--reduced_points", reduced_points, "visual observations kept (farthest-point sampling)")
      ->capture_default_str();
  app.add_option("--normal_neighbors", normal_neighbors, "neighbours for normals when the cloud has none")
      ->capture_default_str();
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
  app.add_option("--threads", m.threads, "threads for GP evaluations; 0: all cores")->capture_default_str();
  int touch_targets = 0;
  app.add_option("--touch_targets", touch_targets,
                 "also list the K best places to touch next (S2: highest GP variance on the side the sensor, "
                 "at the cloud's VIEWPOINT, did not see; approach = the negative estimated normal), in C")
      ->capture_default_str();
  if (auto code = vhgrasp::cli::Parse(app, argc, argv)) return *code;

  return vhgrasp::cli::Guard("vhgrasp-fuse", vhgrasp::cli::kBadInput, [&] {
    g.kernel = vhgrasp::gpis::ParseKernelType(kernel);
    m.track_surface = !full_grid;
    if (reduced_points < 1) throw vhgrasp::InvalidArgument("--reduced_points must be >= 1");
    const vhgrasp::gpis::Gpis gpis(g);
    const vhgrasp::meshing::MarchingCubes marching(m);
    const auto input = vhgrasp::io::ReadCloud(cloud_path);
    vhgrasp::PointCloud cloud = input.cloud;
    const bool estimated = !cloud.has_normals();
    if (estimated) cloud = vhgrasp::perception::WithEstimatedNormals(cloud, normal_neighbors);
    const auto reduced = cloud.Select(vhgrasp::FarthestPointSample(cloud.points, reduced_points));
    std::vector<vhgrasp::Contact> contacts;
    if (!contacts_path.empty()) contacts = vhgrasp::io::ReadContacts(contacts_path);

    // Observations that cannot make a surface are a defect of the input files, not of the command line.
    const auto model = [&] {
      try {
        return gpis.Fit(reduced, contacts);
      } catch (const vhgrasp::InvalidArgument& e) {
        throw vhgrasp::FormatError(cloud_path, "", std::string("cannot fit a surface: ") + e.what());
      }
    }();
    const auto meshed = marching.Run(model);
    const auto& mesh = meshed.mesh;
    if (!mesh_path.empty()) vhgrasp::io::WriteMesh(mesh_path, mesh);
    const auto& r = model.report();
    const bool watertight = vhgrasp::meshing::IsWatertight(mesh);
    const double area = vhgrasp::meshing::Area(mesh);
    const double volume = vhgrasp::meshing::SignedVolume(mesh);
    std::vector<vhgrasp::exploration::TouchTarget> targets;
    if (touch_targets > 0) {
      vhgrasp::exploration::TouchPlanner::Options t;
      t.max_targets = touch_targets;
      targets = vhgrasp::exploration::TouchPlanner(t).Plan(
          model, mesh, input.cloud, contacts, input.cloud.sensor_origin.cast<double>(), std::nullopt);
    }
    vhgrasp::Timings timings;
    timings.Add("fit", r.fit_ms);
    for (const auto& [name, ms] : meshed.timings.entries()) timings.Add("mesh_" + name, ms);

    if (json) {
      nlohmann::ordered_json j;
      j["observations"] = {{"visual_points", r.visual_points},
                           {"visual_normals", r.visual_normals},
                           {"normals_estimated", estimated},
                           {"tactile_points", r.tactile_points},
                           {"tactile_normals", r.tactile_normals},
                           {"outside_points", r.outside_points},
                           {"inside_points", r.inside_points},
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
      o << "object        " << cloud_path << " (" << input.cloud.size() << " points"
        << (estimated ? ", normals estimated" : "") << ")\n"
        << "observations  " << r.visual_points << " visual (" << r.visual_normals << " normals), "
        << r.tactile_points << " tactile (" << r.tactile_normals << " normals), " << r.outside_points
        << " outside, " << r.inside_points << " inside, " << r.merged << " merged; " << r.rows << " rows\n"
        << "kernel        " << vhgrasp::gpis::ToString(r.kernel) << ", "
        << (r.kernel == vhgrasp::gpis::KernelType::kThinPlate ? "R = " : "l = ") << r.kernel_length_m
        << " m, signal variance " << r.signal_variance << ", slope s = " << r.gradient_slope
        << "/m, served radius " << r.served_radius_m << " m, noise scale " << r.noise_scale << ", log ML "
        << r.log_marginal_likelihood << (g.fit_hyperparameters ? " (fitted)" : "") << ", jitter " << r.jitter
        << "\n"
        << "mesh          " << mesh.num_vertices() << " vertices, " << mesh.num_faces() << " faces, "
        << meshed.components << " component(s), watertight " << (watertight ? "yes" : "no") << ", area "
        << area << " m^2, volume " << volume << " m^3\n"
        << "timings (ms)  " << std::fixed << std::setprecision(1);
      o << timings.Report() << "\n";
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
