// vhgrasp-eval: the paper's evaluation (Fig. 5, Table I) in simulation, resumable, with its figures.

#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli_common.hpp"
#include "code_version.hpp"  // generated at build time (tools/CMakeLists.txt)
#include "progress.hpp"
#include "vhgrasp/eval/evaluation.hpp"
#include "vhgrasp/hand/hand_model.hpp"
#include "vhgrasp/io/atomic_write.hpp"
#include "vhgrasp/io/file_hash.hpp"

namespace {

namespace eval = vhgrasp::eval;
namespace fs = std::filesystem;

std::vector<int> ParseIntList(const std::string& option, const std::string& text) {
  std::vector<int> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    int v = 0;
    try {
      v = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size())
      throw vhgrasp::InvalidArgument(option + " " + text + ": '" + item + "' is not an integer");
    out.push_back(v);
  }
  if (out.empty()) throw vhgrasp::InvalidArgument(option + ": give at least one value");
  return out;
}

/// The plotting script: installed beside the data (PREFIX/share/vhgrasp/), else in the source tree.
std::optional<fs::path> PlotScript() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  std::vector<fs::path> candidates;
  if (!ec) candidates.push_back(exe.parent_path().parent_path() / "share" / "vhgrasp" / "plot_eval.py");
  candidates.push_back(fs::path(VHGRASP_SOURCE_TOOLS_DIR) / "eval" / "plot_eval.py");
  for (const auto& c : candidates) {
    if (fs::exists(c, ec)) return c;
  }
  return std::nullopt;
}

extern "C" char** environ;

/// Runs program with args (no shell: nothing in an argument is interpreted) and waits for it. Returns its
/// exit status, or an explanation when it could not be started or was killed.
std::optional<std::string> RunProgram(const std::string& program, const std::vector<std::string>& args) {
  std::vector<char*> argv;
  std::vector<std::string> all{program};
  all.insert(all.end(), args.begin(), args.end());
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int err = posix_spawnp(&pid, program.c_str(), nullptr, nullptr, argv.data(), environ);
  if (err != 0) return "cannot start " + program + ": " + std::strerror(err);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return std::string("waitpid: ") + std::strerror(errno);
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return std::nullopt;
  if (WIFEXITED(status)) return program + " exited with " + std::to_string(WEXITSTATUS(status));
  return program + " was killed by signal " + std::to_string(WTERMSIG(status));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "vhgrasp-eval: the paper's evaluation in simulation. For every object x trial x touch count: a seeded "
      "table scene (random resting pose and turn, a camera within vhgrasp-sim's ranges), the pipeline once "
      "(S1 segmentation, S2 touches with the GPIS refitted after each, S3, S4 planners, S5 filter), every "
      "method ranking the same candidates, and each method's top grasp executed on the true mesh (P_G over "
      "30 "
      "perturbed grasps, +-10 mm; success iff P_G >= 0.8). 'oracle' labels every candidate and picks the "
      "best: the ceiling any scorer can reach on these candidates. 'true_mesh' runs S4 and S5 on the true "
      "mesh instead of the estimate and labels its candidates best epsilon first until one holds: the "
      "ceiling a perfect estimate would give (below 100 % where the hand cannot grasp the object in its "
      "resting pose at all); summary.md then also gives every method over the scenes it grasps. A scene "
      "where S1 finds nothing or no grasp survives is a failure of every method ranking its candidates. "
      "Writes OUT/trials.csv (one row per object, trial, "
      "touches, method), OUT/timings.csv, OUT/summary.md, OUT/fig5.png and OUT/table1.png (with "
      "python3-matplotlib), OUT/run.json. Resumable: rerun the same command after an interruption and it "
      "skips what is done; the same seed gives the same trials.csv for any thread count.\n"
      "Exit codes: 0 ok, 1 usage, 2 unreadable or invalid input (an object file, the split, a folder made "
      "with other options)."};
  std::vector<std::string> sources;
  std::string split_path, out_dir, hand_name = "armar6", touches_text = "1", methods_text = "baseline,oracle";
  int threads = 0;
  bool quiet = false, no_plots = false;
  eval::Evaluator::Options o;
  app.add_option("--objects", sources,
                 "a folder of meshes (every file assimp reads, named by its stem) or a manifest "
                 "(vhgrasp.objects/1, as vhgrasp-objects writes, optional per-object scale); repeatable")
      ->required();
  app.add_option("--split", split_path,
                 "keep only the validation objects of this split (vhgrasp.splits/1, e.g. "
                 "data/splits/objects.json): listed scans, and generated objects of its validation seeds");
  app.add_option("--trials", o.trials, "trials (scenes) per object and touch count")->capture_default_str();
  app.add_option("--touches", touches_text, "touch counts, comma-separated, e.g. 1 or 0,1,2,3,4,5")
      ->capture_default_str();
  app.add_option("--methods", methods_text,
                 "methods, comma-separated: baseline, oracle, dnn (needs a model), true_mesh (plans on the "
                 "true mesh)")
      ->capture_default_str();
  app.add_option("--seed", o.seed, "seed of every scene, touch, plan and perturbation")
      ->check(vhgrasp::cli::kNoSign)
      ->capture_default_str();
  app.add_option("--out", out_dir, "output folder (created; an unfinished run in it is resumed)")->required();
  app.add_option("--hand", hand_name, vhgrasp::cli::HandOptionHelp())->capture_default_str();
  std::string model_path;
  app.add_option("--model", model_path,
                 "the dnn method's network (.vgnn); default: the hand's shipped model (models/HAND.vgnn)");
  vhgrasp::cli::AddThreadsOption(app, threads,
                                 "trials run at once, one per worker; a lone trial's stages on all")
      ->capture_default_str();
  app.add_option("--perturbations", o.truth.perturbations, "ground truth: perturbed grasps per P_G (N)")
      ->capture_default_str();
  const auto apply_planners = vhgrasp::cli::AddPlannerOptions(app, o.pipeline);
  app.add_option("--success_p_g", o.success_p_g, "success threshold on P_G")->capture_default_str();
  const auto apply_segmentation = vhgrasp::cli::AddSegmentationOption(app, o.pipeline.segmenter);
  app.add_flag("--quiet", quiet, "no progress on stderr");
  app.add_flag("--no_plots", no_plots, "do not draw fig5.png and table1.png");
  const auto apply_free_space = vhgrasp::cli::AddOneViewOptions(app, o.pipeline.segmenter);
  vhgrasp::cli::AddFreeSpaceTuningOptions(app, o.pipeline.segmenter, o.pipeline.exploration.gpis);
  vhgrasp::cli::AddSecondLookOptions(app, o.pipeline);
  if (auto code = vhgrasp::cli::Parse(app, argc, argv)) return *code;

  return vhgrasp::cli::Guard("vhgrasp-eval", vhgrasp::cli::kBadInput, [&] {
    const auto wall0 = std::chrono::steady_clock::now();
    o.touches = ParseIntList("--touches", touches_text);
    apply_segmentation();
    apply_free_space();
    apply_planners();
    o.methods.clear();
    std::vector<std::string> method_tokens;
    {
      std::stringstream ss(methods_text);
      std::string m;
      while (std::getline(ss, m, ',')) {
        o.methods.push_back(eval::ParseMethod(m));
        method_tokens.push_back(m);
      }
    }
    const auto pool = vhgrasp::cli::MakePool(threads);
    if (o.truth.perturbations < 1 || o.truth.perturbations > 10000)
      throw vhgrasp::InvalidArgument("--perturbations = " + std::to_string(o.truth.perturbations) +
                                     "; must be in [1, 10000]");
    const fs::path hand_file = vhgrasp::cli::HandFile(hand_name);
    const vhgrasp::hand::HandModel hand = vhgrasp::hand::HandModel::Load(hand_file);
    o.hand_sha256 = vhgrasp::io::Sha256OfFile(hand_file);
    if (std::find(o.methods.begin(), o.methods.end(), eval::Method::kNetwork) != o.methods.end()) {
      const std::optional<fs::path> model =
          model_path.empty() ? vhgrasp::cli::ShippedModel(hand.name()) : std::optional<fs::path>(model_path);
      if (!model)
        throw vhgrasp::InvalidArgument("--methods dnn: no trained network for the hand '" + hand.name() +
                                       "' (models/" + hand.name() + ".vgnn); give --model");
      o.pipeline.model =
          vhgrasp::cli::LoadModel("vhgrasp-eval", *model, hand, vhgrasp::io::Sha256OfFile(hand_file));
      o.model_sha256 = vhgrasp::io::Sha256OfFile(*model);
    }
    const eval::Evaluator evaluator(hand, o);
    std::vector<eval::EvalObject> objects;
    for (const std::string& s : sources) {
      const auto listed = eval::ListObjects(s);
      objects.insert(objects.end(), listed.begin(), listed.end());
    }
    if (!split_path.empty()) objects = eval::SelectValidation(objects, eval::ReadSplit(split_path));
    const long long total =
        static_cast<long long>(objects.size()) * o.trials * static_cast<long long>(o.touches.size());
    if (!quiet) {
      std::cerr << "vhgrasp-eval: " << objects.size() << " objects x " << o.trials << " trials x "
                << o.touches.size() << " touch counts = " << total << " trials, methods " << methods_text
                << ", hand " << hand.name() << ", into " << out_dir << "\n";
    }
    vhgrasp::cli::Progress bar("vhgrasp-eval", "trials", quiet);
    const auto progress = [&](const eval::Progress& p) { bar.Update(p.done, p.total); };
    vhgrasp::sim::ObjectLibrary::Options library;
    const eval::RunReport report =
        eval::RunEvaluation(evaluator, objects, library, out_dir, pool.get(), progress);

    // run.json: what made these files.
    nlohmann::ordered_json run;
    run["format"] = "vhgrasp.eval_run/1";
    run["code_version"] = VHGRASP_CODE_VERSION;
    std::string command;
    for (int i = 0; i < argc; ++i) command += (i ? " " : "") + std::string(argv[i]);
    run["command"] = command;
    run["hand"] = hand.name();
    run["wrist_lift_m"] = hand.wrist_lift_m();
    run["seed"] = o.seed;
    run["trials"] = o.trials;
    run["touches"] = o.touches;
    run["methods"] = method_tokens;
    run["success_p_g"] = o.success_p_g;
    run["ground_truth"] = {{"perturbations", o.truth.perturbations},
                           {"position_range_m", o.truth.position_range_m},
                           {"rotation_range_deg", o.truth.rotation_range_deg}};
    run["hypotheses_per_planner"] = o.pipeline.hypotheses;
    run["threads"] = threads;
    nlohmann::ordered_json objs = nlohmann::ordered_json::array();
    for (const auto& obj : objects) {
      nlohmann::ordered_json j = {{"name", obj.name}, {"file", obj.file.string()}};
      if (obj.scale > 0) j["scale"] = obj.scale;
      if (obj.generator_seed) j["generator_seed"] = *obj.generator_seed;
      j["scene_seed_trial_0"] = evaluator.SceneSeed(obj.name, 0);
      objs.push_back(j);
    }
    run["objects"] = objs;
    run["trials_total"] = report.trials_total;
    run["trials_resumed"] = report.trials_resumed;
    run["trials_run"] = report.trials_run;
    run["wall_s_this_run"] = report.wall_s;
    vhgrasp::io::WriteBytesAtomically(fs::path(out_dir) / "run.json", run.dump(2) + "\n");

    if (!no_plots) {
      const auto script = PlotScript();
      if (!script) {
        std::cerr << "vhgrasp-eval: plot_eval.py not found; no figures drawn\n";
      } else {
        // Debian's interpreter, where python3-matplotlib installs (a python3 earlier on PATH may lack it).
        std::error_code ec;
        const std::string python = fs::exists("/usr/bin/python3", ec) ? "/usr/bin/python3" : "python3";
        if (const auto failed = RunProgram(python, {script->string(), out_dir})) {
          std::cerr << "vhgrasp-eval: drawing the figures failed (needs python3-matplotlib): " << *failed
                    << "; rerun: " << python << " " << std::quoted(script->string()) << " "
                    << std::quoted(out_dir) << "\n";
        }
      }
    }
    std::ifstream summary(fs::path(out_dir) / "summary.md");
    std::cout << summary.rdbuf();
    if (!quiet) {
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
      std::cerr << "vhgrasp-eval: " << report.trials_run << " trials run, " << report.trials_resumed
                << " resumed, in " << vhgrasp::cli::Duration(wall) << "; wrote " << out_dir
                << "/{trials.csv, timings.csv, summary.md, run.json}\n";
    }
    return vhgrasp::cli::kSuccess;
  });
}
