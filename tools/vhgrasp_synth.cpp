// vhgrasp-synth: renders the analytic sample table-top scene (a box and a cylinder) with a pinhole depth
// camera.

#include <iomanip>
#include <iostream>

#include "cli_common.hpp"
#include "vhgrasp/io/cloud_io.hpp"
#include "vhgrasp/sim/primitive_scene.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "vhgrasp-synth: renders the sample scene (a 1.6 x 1.2 m table on a floor, a wall behind it, a 6 x 8 x "
      "12 cm "
      "box and a cylinder, r 3.5 cm, h 11 cm, on it) with a pinhole depth camera and writes the cloud in the "
      "camera's optical frame (VIEWPOINT at the origin).\nExit codes: 0 ok, 1 usage, 2 cannot write."};
  std::string out_path;
  std::string encoding = "binary_compressed";
  vhgrasp::sim::PrimitiveScene::RenderOptions r;
  std::optional<Eigen::Vector3d> position;
  std::optional<Eigen::Vector3d> look_at;
  app.add_option("--out", out_path, "output cloud (.pcd or .ply)")->required();
  app.add_option("--encoding", encoding, "PCD encoding: ascii, binary, binary_compressed")
      ->capture_default_str();
  app.add_option("--width", r.camera.width, "image width [px]")->capture_default_str();
  app.add_option("--height", r.camera.height, "image height [px]")->capture_default_str();
  app.add_option("--fx", r.camera.fx, "focal length x [px]")->capture_default_str();
  app.add_option("--fy", r.camera.fy, "focal length y [px]")->capture_default_str();
  app.add_option("--cx", r.camera.cx, "principal point x [px]")->capture_default_str();
  app.add_option("--cy", r.camera.cy, "principal point y [px]")->capture_default_str();
  // The _W spellings are the flags' earlier names, kept for existing scripts.
  vhgrasp::cli::AddVector3(app, "--camera_position_S,--camera_position_W", position,
                           "camera position in the scene's world frame S [m] (default -0.8 0 0.6)");
  vhgrasp::cli::AddVector3(app, "--look_at_S,--look_at_W", look_at,
                           "point the camera looks at, in S [m] (default 0 0 0.05)");
  app.add_option("--depth_noise_m", r.depth_noise_m, "Gaussian depth noise, standard deviation [m]")
      ->capture_default_str();
  app.add_option("--outlier_fraction", r.outlier_fraction, "fraction of returns replaced by spurious depths")
      ->capture_default_str();
  app.add_option("--seed", r.seed, "seed of the noise and outliers")
      ->check(vhgrasp::cli::kNoSign)
      ->capture_default_str();
  if (auto code = vhgrasp::cli::Parse(app, argc, argv)) return *code;

  return vhgrasp::cli::Guard("vhgrasp-synth", vhgrasp::cli::kBadInput, [&] {
    if (position) r.camera_position_S = *position;
    if (look_at) r.look_at_S = *look_at;
    const auto pcd_encoding = vhgrasp::io::ParsePcdEncoding(encoding);
    const auto scene = vhgrasp::sim::PrimitiveScene::TableTop().Render(r);
    vhgrasp::io::WriteCloud(out_path, scene.cloud_C, pcd_encoding);
    std::cout << "wrote " << out_path << ": " << scene.cloud_C.size() << " points (" << scene.outliers
              << " outliers), camera frame; T_SC =\n"
              << std::fixed << std::setprecision(4) << scene.T_SC.matrix() << "\n";
    return vhgrasp::cli::kSuccess;
  });
}
