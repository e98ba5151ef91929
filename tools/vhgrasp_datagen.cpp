// vhgrasp-datagen: labelled training data for S6, in resumable shards, on one machine or a Slurm array.

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli_common.hpp"
#include "code_version.hpp"  // generated at build time (tools/CMakeLists.txt)
#include "progress.hpp"
#include "vhgrasp/datagen/dataset.hpp"
#include "vhgrasp/hand/hand_model.hpp"
#include "vhgrasp/io/file_hash.hpp"

namespace {

namespace fs = std::filesystem;
namespace datagen = vhgrasp::datagen;

/// "A:B" → {A, B}; InvalidArgument naming the option otherwise.
std::pair<long long, long long> ParseRange(const std::string& option, const std::string& text) {
  const std::size_t colon = text.find(':');
  const auto number = [&](const std::string& s) {
    std::size_t used = 0;
    long long v = -1;
    try {
      v = std::stoll(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (s.empty() || used != s.size() || v < 0 || v > 1'000'000'000)
      throw vhgrasp::InvalidArgument(option + " " + text + ": '" + s +
                                     "' is not an integer in [0, 1000000000]");
    return v;
  };
  if (colon == std::string::npos)
    throw vhgrasp::InvalidArgument(option + " " + text + ": expected A:B (half-open, e.g. 0:100)");
  const long long a = number(text.substr(0, colon)), b = number(text.substr(colon + 1));
  if (b < a) throw vhgrasp::InvalidArgument(option + " " + text + ": B < A");
  return {a, b};
}

std::pair<double, double> ParseMetres(const std::string& option, const std::string& text) {
  const std::size_t colon = text.find(':');
  try {
    if (colon != std::string::npos) {
      std::size_t u1 = 0, u2 = 0;
      const std::string a = text.substr(0, colon), b = text.substr(colon + 1);
      const double lo = std::stod(a, &u1), hi = std::stod(b, &u2);
      if (u1 == a.size() && u2 == b.size()) return {lo, hi};
    }
  } catch (const std::exception&) {
  }
  throw vhgrasp::InvalidArgument(option + " " + text + ": expected MIN:MAX in metres, e.g. 0.08:0.22");
}

fs::path DefaultOut(const std::string& name) {
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  const char* home = std::getenv("HOME");
  fs::path cache = xdg && *xdg ? fs::path(xdg) : fs::path(home && *home ? home : ".") / ".cache";
  return cache / "vhgrasp" / "datasets" / name;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "vhgrasp-datagen: labelled grasps for training S6. Every scene (all drawn from --seed and its index): "
      "an object of the --objects, scaled (real-size objects by up to --scale_jitter, --objects_resized to "
      "--resized_largest_m), dropped on the table in a random resting pose and turn, a camera within "
      "vhgrasp-sim's ranges, the rendered cloud, and the pipeline as vhgrasp-eval runs it: S1, touches "
      "uniform in --touches_min..--touches_max, S3, S4 with both planners, S5. Every S5 candidate becomes a "
      "sample: its 2x32^3 voxel view and 12 pose numbers (the code S6 runs), P_G on the true mesh (30 "
      "perturbations, +-10 mm, the true table: vhgrasp-eval's ground truth), force closure and epsilon of "
      "the unperturbed grasp, and its metadata. Shards of --scenes_per_shard scenes, each written whole "
      "or not at all: rerun the same command after an interruption and it makes only what is missing; a "
      "folder made with other options, objects, hand or code is refused. Files: docs/datagen.md.\n"
      "Exit codes: 0 ok, 1 usage, 2 unreadable or invalid input (an object file, the split, the hand, a "
      "folder made otherwise)."};
  std::vector<std::string> sources, resized_sources;
  std::string split_path, part_text, out_dir, name, hand_name = "armar6", shards_text;
  std::string resized_text = "0.08:0.22";
  int threads = 0;
  bool quiet = false, no_index = false, index_only = false;
  datagen::Options o;
  o.evaluation.truth.perturbations = 30;
  app.add_option("--objects", sources,
                 "a folder of meshes at real size (every file assimp reads, named by its stem) or a manifest "
                 "(vhgrasp.objects/1, optional per-object scale); repeatable");
  app.add_option("--objects_resized", resized_sources,
                 "a folder or manifest of meshes NOT at real size (Dex-Net's KIT meshes): every scene scales "
                 "them by the --resized_largest_m rule; repeatable");
  app.add_option("--split", split_path,
                 "the object split (vhgrasp.splits/1, e.g. data/splits/objects.json): objects it assigns to "
                 "the other part are refused; objects it does not list are taken as given (train only)");
  app.add_option("--part", part_text, "train or validation (required unless --index_only)");
  app.add_option("--out", out_dir,
                 "the data set folder (default ${XDG_CACHE_HOME:-~/.cache}/vhgrasp/datasets/NAME)");
  app.add_option("--name", name, "the data set's name for the default --out (default HAND_PART)");
  app.add_option("--shards", shards_text,
                 "shards A:B to make (half-open; shard s holds scenes [s*K, (s+1)*K))");
  app.add_option("--scenes_per_shard", o.scenes_per_shard, "K, scenes per shard, in [1, 10000]")
      ->capture_default_str();
  app.add_option("--hand", hand_name, vhgrasp::cli::HandOptionHelp())->capture_default_str();
  vhgrasp::cli::AddThreadsOption(app, threads, "scenes run at once, one per worker")->capture_default_str();
  app.add_option("--seed", o.seed, "base seed: scene i's seed comes from (seed, i)")
      ->check(vhgrasp::cli::kNoSign)
      ->capture_default_str();
  app.add_option("--touches_min", o.touches_min, "fewest touches per scene, in [0, 20]")
      ->capture_default_str();
  app.add_option("--touches_max", o.touches_max, "most touches per scene, in [0, 20]")->capture_default_str();
  app.add_option("--scale_jitter", o.scale_jitter,
                 "real-size objects: scale uniform in [1 - j, 1 + j], j in [0, 0.5]")
      ->capture_default_str();
  app.add_option("--resized_largest_m", resized_text,
                 "--objects_resized: the largest side uniform in MIN:MAX [m], lowered where needed so that "
                 "the middle side is at most --resized_middle_max_aperture x the hand's aperture")
      ->capture_default_str();
  app.add_option("--resized_middle_max_aperture", o.resized_middle_max_aperture,
                 "--objects_resized: the middle side's cap as a fraction of the hand's aperture_m, in (0, 2]")
      ->capture_default_str();
  const auto apply_planners = vhgrasp::cli::AddPlannerOptions(app, o.evaluation.pipeline);
  app.add_option("--perturbations", o.evaluation.truth.perturbations,
                 "ground truth: perturbed grasps per P_G (N), in [1, 10000]")
      ->capture_default_str();
  const auto apply_segmentation = vhgrasp::cli::AddSegmentationOption(app, o.evaluation.pipeline.segmenter);
  const auto apply_free_space = vhgrasp::cli::AddOneViewOptions(app, o.evaluation.pipeline.segmenter);
  vhgrasp::cli::AddFreeSpaceTuningOptions(app, o.evaluation.pipeline.segmenter,
                                          o.evaluation.pipeline.exploration.gpis);
  vhgrasp::cli::AddSecondLookOptions(app, o.evaluation.pipeline);
  app.add_flag("--no_index", no_index,
               "do not write index.json at the end (a Slurm array's tasks; the index "
               "job writes it)");
  app.add_flag("--index_only", index_only,
               "only verify the shards in --out (a corrupt or truncated one is removed, to be redone) and "
               "write index.json and README.md");
  app.add_flag("--quiet", quiet, "no progress on stderr");
  if (auto code = vhgrasp::cli::Parse(app, argc, argv)) return *code;

  return vhgrasp::cli::Guard("vhgrasp-datagen", vhgrasp::cli::kBadInput, [&] {
    const auto wall0 = std::chrono::steady_clock::now();
    if (part_text.empty() && !index_only)
      throw vhgrasp::InvalidArgument("--part train|validation is required");
    if (!part_text.empty()) o.part = datagen::ParsePart(part_text);
    if (name.empty() && part_text.empty() && out_dir.empty())
      throw vhgrasp::InvalidArgument(
          "--index_only needs --out, or --part (and --name) for the default folder");
    if (name.empty()) name = fs::path(hand_name).stem().string() + "_" + part_text;
    const fs::path out = out_dir.empty() ? DefaultOut(name) : fs::path(out_dir);
    if (index_only) {
      const datagen::IndexReport r = datagen::WriteIndex(out);
      std::cout << "vhgrasp-datagen: " << out.string() << ": " << r.shards << " complete shards, " << r.scenes
                << " scenes, " << r.samples << " samples";
      if (!r.removed.empty()) {
        std::cout << "; removed " << r.removed.size() << " damaged shard(s) (rerun to remake them):";
        for (long long s : r.removed) std::cout << " " << s;
      }
      std::cout << "\n";
      return vhgrasp::cli::kSuccess;
    }
    if (shards_text.empty())
      throw vhgrasp::InvalidArgument("--shards A:B is required (except with --index_only)");
    if (sources.empty() && resized_sources.empty())
      throw vhgrasp::InvalidArgument("give --objects or --objects_resized");
    const auto [first, last] = ParseRange("--shards", shards_text);
    std::tie(o.resized_largest_min_m, o.resized_largest_max_m) =
        ParseMetres("--resized_largest_m", resized_text);
    apply_segmentation();
    apply_free_space();
    apply_planners();
    o.code_version = VHGRASP_CODE_VERSION;
    const auto pool = vhgrasp::cli::MakePool(threads);
    o.Validate();
    const fs::path hand_file = vhgrasp::cli::HandFile(hand_name);
    const vhgrasp::hand::HandModel hand = vhgrasp::hand::HandModel::Load(hand_file);
    std::vector<datagen::DatasetObject> objects;
    for (const std::string& s : sources) {
      for (const auto& e : vhgrasp::eval::ListObjects(s)) objects.push_back({e, false});
    }
    for (const std::string& s : resized_sources) {
      for (const auto& e : vhgrasp::eval::ListObjects(s)) objects.push_back({e, true});
    }
    if (!split_path.empty())
      objects = datagen::SelectPart(objects, vhgrasp::eval::ReadSplit(split_path), o.part);
    const datagen::Generator generator(hand, vhgrasp::io::Sha256OfFile(hand_file), objects, o);
    if (!quiet) {
      std::cerr << "vhgrasp-datagen: " << objects.size() << " objects, shards " << first << ":" << last
                << " x " << o.scenes_per_shard << " scenes, touches " << o.touches_min << "-" << o.touches_max
                << ", hand " << hand.name() << ", " << pool->threads() << " threads, into " << out.string()
                << "\n";
    }
    vhgrasp::cli::Progress bar("vhgrasp-datagen", "shards", quiet);
    const auto progress = [&](const datagen::Progress& p) {
      bar.Update(p.shards_done, p.shards_total);
      if (!quiet && p.elapsed_s > 0 && p.scenes_run_here > 0) {
        std::cerr << "vhgrasp-datagen: " << std::fixed << std::setprecision(3)
                  << p.scenes_run_here / p.elapsed_s << " scenes/s, " << std::setprecision(2)
                  << p.samples_run_here / p.elapsed_s << " samples/s, " << p.samples_done << " samples\n";
      }
    };
    const datagen::RunReport report = datagen::Run(generator, first, last, out, pool.get(), progress);
    if (!no_index) {
      const datagen::IndexReport r = datagen::WriteIndex(out);
      if (!r.removed.empty()) {
        std::cerr << "vhgrasp-datagen: removed " << r.removed.size()
                  << " damaged shard(s); rerun the same command to remake them\n";
      }
      std::cout << "vhgrasp-datagen: " << out.string() << ": " << r.shards << " complete shards, " << r.scenes
                << " scenes, " << r.samples << " samples\n";
    }
    if (!quiet) {
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
      std::cerr << "vhgrasp-datagen: " << report.shards - report.shards_skipped << " shards made, "
                << report.shards_skipped << " complete before, " << report.samples_run << " samples, in "
                << vhgrasp::cli::Duration(wall) << "\n";
    }
    return vhgrasp::cli::kSuccess;
  });
}
