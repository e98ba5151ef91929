// vhgrasp-objects: seeded procedural training objects, written as meshes with a manifest.

#include <filesystem>
#include <iostream>

#include "cli_common.hpp"
#include "progress.hpp"
#include "vhgrasp/io/atomic_write.hpp"
#include "vhgrasp/io/mesh_io.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"
#include "vhgrasp/sim/object_generator.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "vhgrasp-objects: makes N procedural training objects (boxes, flat boxes, cylinders, spheres, "
      "ellipsoids, superquadrics, bottles, mugs, spray bottles, drill-like tools; largest side 2-25 cm) from "
      "a "
      "seed, and writes DIR/<kind>_<index>.ply (metres, upright, bottom at z = 0) and DIR/manifest.json "
      "(name, "
      "kind, file, dimensions_m, extent_m, volume_m3, faces). Object i of seed S is always the same.\n"
      "Exit codes: 0 ok, 1 usage, 2 cannot write."};
  int count = 10;
  std::uint64_t seed = 1;
  int first = 0;
  std::string out_dir;
  std::vector<std::string> kinds;
  vhgrasp::sim::ObjectGenerator::Options o;
  // Bounded so that first + count stays an int (object indices are ints).
  app.add_option("--count", count, "objects to make")->capture_default_str()->check(CLI::Range(0, 1'000'000));
  app.add_option("--seed", seed, "random seed")->check(vhgrasp::cli::kNoSign)->capture_default_str();
  app.add_option("--first", first, "index of the first object (to extend a set)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1'000'000'000));
  app.add_option("--out", out_dir, "output folder (created if missing)")->required();
  bool quiet = false;
  app.add_flag("--quiet", quiet, "no progress on stderr");
  app.add_option("--kinds", kinds,
                 "draw only these kinds: box flat_box cylinder sphere ellipsoid superquadric bottle mug "
                 "spray_bottle drill (default: all)")
      ->delimiter(',');
  app.add_option("--max_faces", o.max_faces, "face budget per mesh")->capture_default_str();
  app.add_option(
         "--resolution_m", o.resolution_m,
         "marching-cubes spacing [m]; 0: largest side / 25 or thinnest part / 2.5, within [1.5, 5] mm")
      ->capture_default_str();
  int threads = 0;
  vhgrasp::cli::AddThreadsOption(app, threads, "objects made at once");
  if (auto code = vhgrasp::cli::Parse(app, argc, argv)) return *code;

  return vhgrasp::cli::Guard("vhgrasp-objects", vhgrasp::cli::kBadInput, [&] {
    namespace fs = std::filesystem;
    for (const std::string& k : kinds) o.kinds.push_back(vhgrasp::sim::ParseObjectKind(k));
    const vhgrasp::sim::ObjectGenerator generator(o);
    const auto pool = vhgrasp::cli::MakePool(threads);
    std::error_code ec;
    fs::create_directories(out_dir, ec);
    if (ec) throw vhgrasp::IoError(out_dir, "cannot create the folder: " + ec.message());
    nlohmann::ordered_json manifest;
    manifest["format"] = "vhgrasp.objects/1";
    manifest["seed"] = seed;
    manifest["objects"] = nlohmann::ordered_json::array();
    vhgrasp::cli::Progress bar("vhgrasp-objects", "objects", quiet);
    constexpr int kChunk = 16;
    for (int start = 0; start < count; start += kChunk) {
      const int n = std::min(kChunk, count - start);
      for (auto& g : generator.GenerateMany(first + start, n, seed, pool.get())) {
        const std::string file = g.name + ".ply";
        vhgrasp::io::WriteMeshPly(fs::path(out_dir) / file, g.mesh);
        nlohmann::ordered_json dims = nlohmann::ordered_json::object();
        for (const auto& [name, value] : g.dimensions_m) dims[name] = value;
        const Eigen::Vector3d extent =
            (g.mesh.vertices.rowwise().maxCoeff() - g.mesh.vertices.rowwise().minCoeff()).cast<double>();
        manifest["objects"].push_back({{"name", g.name},
                                       {"kind", std::string(vhgrasp::sim::ToString(g.kind))},
                                       {"index", g.index},
                                       {"file", file},
                                       {"dimensions_m", dims},
                                       {"extent_m", vhgrasp::cli::ToJson(extent)},
                                       {"volume_m3", vhgrasp::meshing::SignedVolume(g.mesh)},
                                       {"faces", g.mesh.num_faces()}});
      }
      bar.Update(start + n, count);
    }
    const fs::path manifest_path = fs::path(out_dir) / "manifest.json";
    vhgrasp::io::WriteBytesAtomically(manifest_path, manifest.dump(2) + "\n");
    std::cout << "wrote " << count << " objects and " << manifest_path.string() << "\n";
    return vhgrasp::cli::kSuccess;
  });
}
