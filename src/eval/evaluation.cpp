#include "vhgrasp/eval/evaluation.hpp"
#include "io/json_read.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "core/parallel.hpp"
#include "eval/config.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/random.hpp"
#include "vhgrasp/hand/collision.hpp"
#include "vhgrasp/io/atomic_write.hpp"
#include "vhgrasp/meshing/decimate.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"
#include "vhgrasp/perception/segmenter.hpp"
#include "vhgrasp/quality/wrench_space.hpp"
#include "vhgrasp/scoring/grasp_network.hpp"
#include "vhgrasp/scoring/scorer.hpp"

namespace vhgrasp::eval {
namespace fs = std::filesystem;

std::string_view ToString(Method method) {
  switch (method) {
    case Method::kBaseline:
      return "baseline";
    case Method::kNetwork:
      return "dnn";
    case Method::kOracle:
      return "oracle";
    case Method::kTrueMesh:
      return "true_mesh";
  }
  return "?";
}

Method ParseMethod(std::string_view text) {
  if (text == "baseline") return Method::kBaseline;
  if (text == "dnn") return Method::kNetwork;
  if (text == "oracle") return Method::kOracle;
  if (text == "true_mesh") return Method::kTrueMesh;
  throw InvalidArgument("evaluation method '" + std::string(text) +
                        "': expected baseline, dnn, oracle or true_mesh");
}

namespace {

nlohmann::json ReadJson(const fs::path& path) {
  return io::detail::ParseJson(io::detail::ReadInputFile(path, 64u << 20, "JSON file"), path);
}

const nlohmann::json& Field(const fs::path& path, const nlohmann::json& j, const std::string& where,
                            const char* key) {
  if (!j.is_object() || !j.contains(key)) throw FormatError(path, where + key, "missing");
  return j.at(key);
}

std::string StringField(const fs::path& path, const nlohmann::json& j, const std::string& where,
                        const char* key) {
  const nlohmann::json& v = Field(path, j, where, key);
  if (!v.is_string())
    throw FormatError(path, where + key, "expected a string, found " + io::detail::Brief(v));
  return v.get<std::string>();
}

/// FNV-1a, 64 bit: a name's hash that never changes between runs, compilers or platforms.
std::uint64_t StableHash(std::string_view text) {
  std::uint64_t h = 14695981039346656037ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

}  // namespace

namespace {

/// An object's name goes into CSV rows, file names and seeds: letters, digits, '_', '.', '-', at most 100.
void CheckObjectName(const fs::path& source, const std::string& where, const std::string& name) {
  const bool ok =
      !name.empty() && name.size() <= 100 && std::all_of(name.begin(), name.end(), [](unsigned char c) {
        return std::isalnum(c) || c == '_' || c == '.' || c == '-';
      });
  if (!ok) {
    std::string shown = name.substr(0, 60);
    for (char& c : shown) {
      if (c == '\n' || c == '\r') c = ' ';
    }
    throw FormatError(
        source, where,
        "object name '" + shown + "': expected 1-100 characters of letters, digits, '_', '.' and '-'");
  }
}

}  // namespace

std::vector<EvalObject> ListObjects(const fs::path& source) {
  std::error_code ec;
  std::vector<EvalObject> out;
  if (fs::is_directory(source, ec)) {
    for (const fs::path& f : sim::MeshFilesIn(source)) {
      CheckObjectName(source, f.filename().string(), f.stem().string());
      out.push_back({f.stem().string(), f, 0.0, std::nullopt});
    }
    return out;
  }
  if (!fs::exists(source, ec))
    throw IoError(source, "does not exist (expected a folder of meshes or a manifest)");
  const nlohmann::json j = ReadJson(source);
  const std::string format = StringField(source, j, "", "format");
  if (format != "vhgrasp.objects/1")
    throw FormatError(source, "format", "expected \"vhgrasp.objects/1\", found \"" + format + "\"");
  const nlohmann::json& objects = Field(source, j, "", "objects");
  if (!objects.is_array() || objects.empty())
    throw FormatError(source, "objects", "expected a non-empty array");
  std::optional<std::uint64_t> seed;
  if (j.contains("seed")) {
    if (!j.at("seed").is_number_unsigned()) throw FormatError(source, "seed", "expected an unsigned integer");
    seed = j.at("seed").get<std::uint64_t>();
  }
  std::set<std::string> names;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const std::string where = "objects[" + std::to_string(i) + "].";
    EvalObject o;
    o.generator_seed = seed;
    o.file = source.parent_path() / StringField(source, objects[i], where, "file");
    o.name =
        objects[i].contains("name") ? StringField(source, objects[i], where, "name") : o.file.stem().string();
    if (objects[i].contains("scale")) {
      const nlohmann::json& s = objects[i].at("scale");
      if (!s.is_number() || !(s.get<double>() > 0.0) || !std::isfinite(s.get<double>()))
        throw FormatError(source, where + "scale", "expected a number > 0, found " + io::detail::Brief(s));
      o.scale = s.get<double>();
    }
    CheckObjectName(source, where + "name", o.name);
    if (!names.insert(o.name).second)
      throw FormatError(source, where + "name", "'" + o.name + "' given twice");
    out.push_back(o);
  }
  return out;
}

ObjectSplit ReadSplit(const fs::path& path) {
  const nlohmann::json j = ReadJson(path);
  const std::string format = StringField(path, j, "", "format");
  if (format != "vhgrasp.splits/1")
    throw FormatError(path, "format", "expected \"vhgrasp.splits/1\", found \"" + format + "\"");
  ObjectSplit s;
  const auto names = [&](const char* key) {
    const nlohmann::json& a = Field(path, j, "", key);
    if (!a.is_array()) throw FormatError(path, key, "expected an array of object names");
    std::vector<std::string> out;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!a[i].is_string())
        throw FormatError(path, std::string(key) + "[" + std::to_string(i) + "]", "expected a name");
      out.push_back(a[i].get<std::string>());
    }
    return out;
  };
  s.train = names("train");
  s.validation = names("validation");
  for (const std::string& v : s.validation) {
    if (std::find(s.train.begin(), s.train.end(), v) != s.train.end())
      throw FormatError(path, "validation", "'" + v + "' is in train too");
  }
  const nlohmann::json& g = Field(path, j, "", "generated");
  const auto range = [&](const char* key, std::uint64_t& first, std::uint64_t& last) {
    const nlohmann::json& r = Field(path, g, "generated.", key);
    if (!r.is_array() || r.size() != 2 || !r[0].is_number_unsigned() || !r[1].is_number_unsigned() ||
        r[0].get<std::uint64_t>() > r[1].get<std::uint64_t>())
      throw FormatError(path, std::string("generated.") + key, "expected [first, last] seeds, first <= last");
    first = r[0].get<std::uint64_t>();
    last = r[1].get<std::uint64_t>();
  };
  range("train_seeds", s.train_seed_first, s.train_seed_last);
  range("validation_seeds", s.validation_seed_first, s.validation_seed_last);
  if (s.train_seed_first <= s.validation_seed_last && s.validation_seed_first <= s.train_seed_last)
    throw FormatError(path, "generated", "the train and validation seed ranges overlap");
  return s;
}

std::vector<EvalObject> SelectValidation(const std::vector<EvalObject>& objects, const ObjectSplit& split) {
  std::vector<EvalObject> out;
  for (const EvalObject& o : objects) {
    if (o.generator_seed) {
      const std::uint64_t s = *o.generator_seed;
      if (s >= split.train_seed_first && s <= split.train_seed_last) {
        throw InvalidArgument("object '" + o.name + "' was generated from seed " + std::to_string(s) +
                              ", a training seed of the split (" + std::to_string(split.train_seed_first) +
                              "–" + std::to_string(split.train_seed_last) + "): not a validation object");
      }
      if (s >= split.validation_seed_first && s <= split.validation_seed_last) out.push_back(o);
    } else if (std::find(split.validation.begin(), split.validation.end(), o.name) !=
               split.validation.end()) {
      out.push_back(o);
    }
  }
  if (out.empty())
    throw InvalidArgument("no validation object among the " + std::to_string(objects.size()) + " given");
  return out;
}

void Evaluator::Options::Validate() const {
  if (trials < 1 || trials > 100000)
    throw InvalidArgument("Evaluator::Options::trials = " + std::to_string(trials) +
                          "; must be in [1, 100000]");
  if (touches.empty()) throw InvalidArgument("Evaluator::Options::touches is empty; give at least one count");
  for (int t : touches) {
    if (t < 0 || t > 20)
      throw InvalidArgument("Evaluator::Options::touches: " + std::to_string(t) +
                            "; each must be in [0, 20]");
  }
  if (std::set<int>(touches.begin(), touches.end()).size() != touches.size())
    throw InvalidArgument("Evaluator::Options::touches: a count is given twice");
  if (methods.empty()) throw InvalidArgument("Evaluator::Options::methods is empty; give at least one");
  if (std::set<Method>(methods.begin(), methods.end()).size() != methods.size())
    throw InvalidArgument("Evaluator::Options::methods: a method is given twice");
  if (!(success_p_g > 0.0 && success_p_g <= 1.0))
    throw InvalidArgument("Evaluator::Options::success_p_g = " + FormatValue(success_p_g) +
                          "; must be in (0, 1]");
  pipeline.Validate();
  simulator.Validate();
  simulation.Validate();
  truth.Validate();
}

struct Evaluator::TrueMeshCache {
  std::mutex mutex;
  std::map<std::pair<std::string, int>, TrialRow> rows;
};

Evaluator::Evaluator(const hand::HandModel& hand, Options options)
    : hand_(hand), options_(std::move(options)), true_mesh_cache_(std::make_shared<TrueMeshCache>()) {
  options_.Validate();
  for (Method m : options_.methods) {
    if (m == Method::kNetwork) scoring::MakeScorer(scoring::Method::kNetwork, options_.pipeline.model);
  }
}

std::uint64_t Evaluator::SceneSeed(std::string_view object, int trial) const {
  const std::uint64_t per_object = Rng(options_.seed, StableHash(object)).NextU64();
  return Rng(per_object, static_cast<std::uint64_t>(trial)).NextU64();
}

GroundTruth::GroundTruth(const sim::SimulatedScene& scene)
    : scene_(scene),
      mesh_(scene.truth_C),
      centre_(meshing::VolumeCentroid(scene.truth_C)),
      lambda_(quality::TorqueScale(scene.truth_C, centre_)) {}

quality::GraspQuality GroundTruth::Label(const hand::HandModel& hand,
                                         quality::GraspEvaluator::Options options, std::uint64_t seed,
                                         std::uint64_t stream, const Grasp& grasp,
                                         const Eigen::Isometry3d& T_CW, const ThreadPool* pool) const {
  options.seed = Rng(seed, stream).NextU64();
  options.preshape = grasp.preshape;
  return quality::GraspEvaluator(hand, mesh_, centre_, lambda_, options)
      .Evaluate(T_CW * grasp.pose_W, scene_.table_C, pool);
}

namespace {

std::string OneLine(std::string text, std::size_t max = 300) {
  for (char& c : text) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  if (text.size() > max) text = text.substr(0, max - 3) + "...";
  return text;
}

/// A planner's outcome counts, without its timings (a failure reason must be the same on every run).
std::string Outcomes(const planning::PlannerResult& r) {
  std::ostringstream o;
  o << r.grasps.size() << " of " << r.attempts << " hypotheses kept";
  std::string sep = " (";
  for (const auto& [name, count] : r.outcomes) {
    if (count == 0) continue;
    o << sep << name << " " << count;
    sep = ", ";
  }
  if (sep != " (") o << ")";
  return o.str();
}

/// P_G alone (the nominal grasp's hull skipped).
double PG(const hand::HandModel& hand, const GroundTruth& truth, quality::GraspEvaluator::Options options,
          std::uint64_t seed, std::uint64_t stream, const Grasp& g, const Eigen::Isometry3d& T_CW,
          const ThreadPool* pool) {
  options.nominal_hull = false;
  return truth.Label(hand, options, seed, stream, g, T_CW, pool).p_g;
}

/// The true_mesh method's row (its object, trial, touches and method left to the caller): S4 and S5 on the
/// true mesh in the scene frame S1 makes from the true table, its candidates labelled best ε first until one
/// holds. Adds its stages' times ("true_mesh_S4", "true_mesh_truth") to timings.
TrialRow TrueMeshRow(const hand::HandModel& hand, const Evaluator::Options& o, const pipeline::Pipeline& pipe,
                     const GroundTruth& truth, std::uint64_t seed, const ThreadPool* pool, Timings& timings) {
  const sim::SimulatedScene& scene = truth.scene();
  TrialRow row;
  const Eigen::Isometry3d T_CW = perception::SceneFrameFrom(
      scene.table_C, scene.truth_C.vertices.cast<double>().rowwise().mean(), Eigen::Vector3d::Zero());
  const Eigen::Isometry3f T_WC = T_CW.inverse().cast<float>();
  const auto t0 = std::chrono::steady_clock::now();
  TriangleMesh truth_W = scene.truth_C;
  truth_W.vertices = (T_WC.linear() * truth_W.vertices).colwise() + T_WC.translation();
  pipeline::RunArgs args;
  args.seed = seed;
  args.pool = pool;
  // Decimated as the estimate is. A scan the object library cleaned of degenerate faces may be left with a
  // few open or non-manifold edges, which the decimation refuses: closed first (the mug, the sponge and the
  // tuna can of the YCB scans); one that cannot be is planned on whole (slower: 20 s against 6 s on the
  // sponge with the jaw).
  TriangleMesh planning_W;
  try {
    planning_W = meshing::Decimate(meshing::ClosedCopy(truth_W), pipe.options().planning_max_faces);
  } catch (const InvalidArgument&) {
    planning_W = std::move(truth_W);
  }
  const pipeline::MeshPlan plan = pipe.PlanOnMesh(planning_W, args);
  const auto t1 = std::chrono::steady_clock::now();
  timings.Add("true_mesh_S4", std::chrono::duration<double, std::milli>(t1 - t0).count());
  const std::vector<Grasp>& candidates = plan.filter.kept;
  row.hypotheses = static_cast<int>(plan.surface.grasps.size() + plan.skeleton.grasps.size());
  row.after_s5 = static_cast<int>(candidates.size());
  for (const Grasp& g : candidates) {
    row.after_s5_skeleton += g.planner == "skeleton" ? 1 : 0;
    row.after_s5_surface += g.planner == "surface" ? 1 : 0;
    row.after_s5_top += g.planner == "top" ? 1 : 0;
  }
  if (candidates.empty()) {
    row.failure_stage = row.hypotheses == 0 ? "S4" : "S5";
    row.failure_reason =
        OneLine(row.hypotheses == 0 ? "S4 on the true mesh kept no hypothesis: surface " +
                                          Outcomes(plan.surface) + "; skeleton " + Outcomes(plan.skeleton)
                                    : "S5 on the true mesh: " + plan.filter.Report());
    return row;
  }
  // Best ε first (the first of equals first), each labelled until one holds.
  std::vector<int> order(candidates.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return candidates[static_cast<std::size_t>(a)].quality > candidates[static_cast<std::size_t>(b)].quality;
  });
  for (int i : order) {
    const double p_g = PG(hand, truth, o.truth, seed, 2'000'000ULL + static_cast<std::uint64_t>(i),
                          candidates[static_cast<std::size_t>(i)], T_CW, pool);
    if (p_g > row.p_g) row.p_g = p_g;
    if (p_g >= o.success_p_g) break;
  }
  row.score = row.p_g;
  row.success = row.p_g >= o.success_p_g;
  timings.Add("true_mesh_truth",
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count());
  return row;
}

}  // namespace

namespace {

/// The pipeline of a trial with `touches` touches: the evaluation's options, scored by the baseline (every
/// method ranks the same candidates; S6 runs per method after S5).
pipeline::Pipeline::Options TrialPipeline(const Evaluator::Options& o, int touches) {
  pipeline::Pipeline::Options po = o.pipeline;
  po.exploration.touches = touches;
  po.method = scoring::Method::kBaseline;
  return po;
}

}  // namespace

SceneCandidates Evaluator::PlanScene(const sim::SimObject& object, std::uint64_t seed, int touches,
                                     const ThreadPool* pool,
                                     const sim::SceneSimulator::Options* simulator) const {
  const Options& o = options_;
  SceneCandidates c;
  const pipeline::Pipeline pipe(hand_, TrialPipeline(o, touches));
  const sim::SceneSimulator::Options& simo = simulator ? *simulator : o.simulator;
  pipeline::SimulationOptions so = o.simulation;
  so.error_samples = 0;
  pipeline::RunArgs args;
  args.pool = pool;
  std::string stage = "sim";
  args.progress = [&](std::string_view s) { stage = std::string(s.substr(0, 2)); };
  try {
    c.perceived = pipeline::PerceiveSimulatedScene(pipe, sim::SceneSimulator(simo), object, seed, so, args);
    for (const auto& [name, ms] : c.perceived->scene.timings.entries()) c.timings.Add(name, ms);
    c.plan = pipe.Candidates(c.perceived->scene.frame.cloud_C, std::move(c.perceived->estimate), args);
    for (const auto& [name, ms] : c.plan.timings.entries()) c.timings.Add(name, ms);
    if (c.plan.retry)
      c.second_look = !c.plan.retry->failed.empty() ? "failed" : c.plan.retry->used() ? "used" : "first";
  } catch (const Error& e) {
    // S1 found nothing, the surface could not be estimated, ...: a failed scene, never a skip.
    c.failure_stage = stage;
    c.failure_reason = OneLine(e.what());
    return c;
  }
  c.hypotheses = static_cast<int>(c.plan.surface.grasps.size() + c.plan.skeleton.grasps.size());
  for (const Grasp& g : c.candidates()) ++c.by_planner[g.planner];
  if (c.candidates().empty()) {
    if (c.hypotheses == 0) {
      c.failure_stage = "S4";
      c.failure_reason = OneLine("S4 kept no hypothesis: surface " + Outcomes(c.plan.surface) +
                                 "; skeleton " + Outcomes(c.plan.skeleton));
    } else {
      c.failure_stage = "S5";
      c.failure_reason = OneLine(c.plan.filter.Report());
    }
  }
  return c;
}

TrialResult Evaluator::RunTrial(const sim::SimObject& object, int trial, int touches,
                                const ThreadPool* pool) const {
  const Options& o = options_;
  TrialResult r;
  r.timings.object = object.name;
  r.timings.trial = trial;
  r.timings.touches = touches;
  const std::uint64_t seed = SceneSeed(object.name, trial);
  SceneCandidates c = PlanScene(object, seed, touches, pool);
  r.timings.stages = c.timings;
  const auto rows_with = [&](const std::string& stage, const std::string& reason, int hypotheses,
                             int after_s5) {
    r.rows.clear();
    for (Method m : o.methods) {
      TrialRow row;
      row.object = object.name;
      row.trial = trial;
      row.touches = touches;
      row.method = std::string(ToString(m));
      row.hypotheses = hypotheses;
      row.after_s5 = after_s5;
      row.after_s5_skeleton = c.by_planner["skeleton"];
      row.after_s5_surface = c.by_planner["surface"];
      row.after_s5_top = c.by_planner["top"];
      row.failure_stage = stage;
      row.failure_reason = reason;
      if (m != Method::kTrueMesh) row.second_look = c.second_look;
      r.rows.push_back(row);
    }
  };

  // The true_mesh row does not depend on the estimate: made last, whatever became of the others.
  const auto true_row = std::find(o.methods.begin(), o.methods.end(), Method::kTrueMesh);
  std::optional<sim::SimulatedScene> again;  // the scene once more, for true_mesh, when S1 threw
  std::optional<GroundTruth> truth;          // built once, for the first label
  const auto truth_of = [&](const sim::SimulatedScene& scene) -> const GroundTruth& {
    if (!truth) truth.emplace(scene);
    return *truth;
  };
  const auto finish = [&]() -> TrialResult& {
    if (true_row == o.methods.end()) return r;
    TrialRow& row = r.rows[static_cast<std::size_t>(true_row - o.methods.begin())];
    const std::pair<std::string, int> key{object.name, trial};
    std::optional<TrialRow> cached;
    {
      const std::lock_guard<std::mutex> lock(true_mesh_cache_->mutex);
      const auto it = true_mesh_cache_->rows.find(key);
      if (it != true_mesh_cache_->rows.end()) cached = it->second;
    }
    if (!cached) {
      const pipeline::Pipeline pipe(hand_, TrialPipeline(o, touches));
      // S1 threw: the same scene again (deterministic for the seed).
      const sim::SimulatedScene& scene =
          c.perceived ? c.perceived->scene
                      : again.emplace(sim::SceneSimulator(o.simulator).Run(object, seed, pool));
      cached = TrueMeshRow(hand_, o, pipe, truth_of(scene), seed, pool, r.timings.stages);
      const std::lock_guard<std::mutex> lock(true_mesh_cache_->mutex);
      true_mesh_cache_->rows.emplace(key, *cached);
    }
    TrialRow made = std::move(*cached);
    made.object = row.object;
    made.trial = row.trial;
    made.touches = row.touches;
    made.method = row.method;
    row = std::move(made);
    return r;
  };
  const std::vector<Grasp>& candidates = c.candidates();
  const int n = static_cast<int>(candidates.size());
  if (!c.failure_stage.empty()) {
    rows_with(c.failure_stage, c.failure_reason, c.failure_stage == "S5" ? c.hypotheses : 0, 0);
    return finish();
  }
  rows_with("", "", c.hypotheses, n);

  // The ground truth, in C: the true mesh, its volume centroid, the true table.
  const GroundTruth& ground = truth_of(c.perceived->scene);
  const pipeline::PlanResult& plan = c.plan;
  const Eigen::Isometry3d& T_CW = plan.scene.T_CW;
  std::vector<double> p_g(static_cast<std::size_t>(n), -1.0);
  // On pool: the oracle's labels as its items (each evaluation's perturbations then run inside one), the
  // pick's perturbations over the pool.
  const auto label = [&](int i) {
    if (p_g[static_cast<std::size_t>(i)] >= 0.0) return;  // computed once per trial, shared by the methods
    p_g[static_cast<std::size_t>(i)] =
        PG(hand_, ground, o.truth, seed, CandidateLabelStream(static_cast<std::size_t>(i)),
           candidates[static_cast<std::size_t>(i)], T_CW, pool);
  };
  const auto time_ms = [](auto&& fn) {
    const auto t0 = std::chrono::steady_clock::now();
    fn();
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  };
  for (std::size_t k = 0; k < o.methods.size(); ++k) {
    const Method m = o.methods[k];
    if (m == Method::kTrueMesh) continue;
    TrialRow& row = r.rows[k];
    const std::string name(ToString(m));
    int pick = 0;
    if (m == Method::kOracle) {
      const double ms = time_ms(
          [&] { detail::ParallelFor(pool, n, [&](int, long long i) { label(static_cast<int>(i)); }); });
      r.timings.stages.Add(name + "_truth", ms);
      int good = 0;
      for (int i = 0; i < n; ++i) {
        if (p_g[static_cast<std::size_t>(i)] > p_g[static_cast<std::size_t>(pick)]) pick = i;
        good += p_g[static_cast<std::size_t>(i)] >= o.success_p_g ? 1 : 0;
      }
      row.score = p_g[static_cast<std::size_t>(pick)];
      row.good_fraction = static_cast<double>(good) / n;
    } else {
      std::vector<double> scores;
      const double s6 = time_ms([&] {
        const std::unique_ptr<scoring::Scorer> scorer = scoring::MakeScorer(
            m == Method::kBaseline ? scoring::Method::kBaseline : scoring::Method::kNetwork,
            o.pipeline.model);
        const scoring::ScoringContext context{*plan.exploration.model, plan.mesh_W, plan.scene.object_W,
                                              plan.contacts_W, pool};
        scores = scorer->Score(candidates, context);
      });
      r.timings.stages.Add(name + "_S6", s6);
      for (int i = 1; i < n; ++i) {
        if (scores[static_cast<std::size_t>(i)] > scores[static_cast<std::size_t>(pick)])
          pick = i;  // first best
      }
      row.score = scores[static_cast<std::size_t>(pick)];
      r.timings.stages.Add(name + "_truth", time_ms([&] { label(pick); }));
    }
    row.p_g = p_g[static_cast<std::size_t>(pick)];
    row.success = row.p_g >= o.success_p_g;
  }
  return finish();
}

// ---------------------------------------------------------------------------------------------------------
// CSV

namespace {

const char* const kTrialsHeader =
    "object,trial,touches,method,success,p_g,score,hypotheses,after_s5,failure_stage,failure_reason,"
    "good_fraction,after_s5_skeleton,after_s5_surface,after_s5_top,second_look";
constexpr std::size_t kTrialsFields = 16;
const char* const kTimingsHeader = "object,trial,touches,stage,ms";

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

std::string Number(double v) {
  if (std::isnan(v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string FormatRow(const TrialRow& r) {
  std::ostringstream o;
  o << CsvField(r.object) << ',' << r.trial << ',' << r.touches << ',' << r.method << ','
    << (r.success ? 1 : 0) << ',' << Number(r.p_g) << ',' << Number(r.score) << ',' << r.hypotheses << ','
    << r.after_s5 << ',' << r.failure_stage << ',' << CsvField(r.failure_reason) << ','
    << Number(r.good_fraction) << ',' << r.after_s5_skeleton << ',' << r.after_s5_surface << ','
    << r.after_s5_top << ',' << r.second_look << '\n';
  return o.str();
}

std::string FormatTimings(const TrialTimings& t) {
  std::ostringstream o;
  for (const auto& [stage, ms] : t.stages.entries()) {
    o << CsvField(t.object) << ',' << t.trial << ',' << t.touches << ',' << stage << ',' << Number(ms)
      << '\n';
  }
  return o.str();
}

/// Splits one CSV record (quotes as written by CsvField); nullopt when a quote is left open.
std::optional<std::vector<std::string>> SplitCsv(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        out.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        out.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  if (quoted) return std::nullopt;
  return out;
}

/// The complete lines of a file (a last line without its newline, a write cut short, is left out) and
/// whether such a partial line was there.
std::vector<std::string> ReadLines(const fs::path& path, bool* partial_tail) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path, "cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t end = text.find('\n', start);
    if (end == std::string::npos) break;
    lines.push_back(text.substr(start, end - start));
    start = end + 1;
  }
  if (partial_tail) *partial_tail = start < text.size();
  return lines;
}

double ParseDouble(const fs::path& path, std::size_t line, const char* column, const std::string& s) {
  if (s.empty()) return std::numeric_limits<double>::quiet_NaN();
  try {
    std::size_t used = 0;
    const double v = std::stod(s, &used);
    if (used == s.size()) return v;
  } catch (const std::exception&) {
  }
  throw FormatError(path, "line " + std::to_string(line) + ", column " + column,
                    "expected a number, found '" + s + "'");
}

int ParseInt(const fs::path& path, std::size_t line, const char* column, const std::string& s) {
  try {
    std::size_t used = 0;
    const int v = std::stoi(s, &used);
    if (used == s.size()) return v;
  } catch (const std::exception&) {
  }
  throw FormatError(path, "line " + std::to_string(line) + ", column " + column,
                    "expected an integer, found '" + s + "'");
}

TrialRow ParseRow(const fs::path& path, std::size_t line_no, const std::string& line) {
  const auto f = SplitCsv(line);
  if (!f || f->size() != kTrialsFields)
    throw FormatError(path, "line " + std::to_string(line_no),
                      "expected " + std::to_string(kTrialsFields) + " comma-separated fields (" +
                          std::string(kTrialsHeader) + ")");
  const std::vector<std::string>& v = *f;
  TrialRow r;
  r.object = v[0];
  r.trial = ParseInt(path, line_no, "trial", v[1]);
  r.touches = ParseInt(path, line_no, "touches", v[2]);
  r.method = v[3];
  if (v[4] != "0" && v[4] != "1")
    throw FormatError(path, "line " + std::to_string(line_no) + ", column success",
                      "expected 0 or 1, found '" + v[4] + "'");
  r.success = v[4] == "1";
  r.p_g = ParseDouble(path, line_no, "p_g", v[5]);
  r.score = ParseDouble(path, line_no, "score", v[6]);
  r.hypotheses = ParseInt(path, line_no, "hypotheses", v[7]);
  r.after_s5 = ParseInt(path, line_no, "after_s5", v[8]);
  r.failure_stage = v[9];
  r.failure_reason = v[10];
  r.good_fraction = ParseDouble(path, line_no, "good_fraction", v[11]);
  r.after_s5_skeleton = ParseInt(path, line_no, "after_s5_skeleton", v[12]);
  r.after_s5_surface = ParseInt(path, line_no, "after_s5_surface", v[13]);
  r.after_s5_top = ParseInt(path, line_no, "after_s5_top", v[14]);
  r.second_look = v[15];
  // A resumed row is input like any other: values outside what a run writes are refused, not summarized.
  const auto range = [&](const char* column, double value, double lo, double hi) {
    if (!(value >= lo && value <= hi))
      throw FormatError(path, "line " + std::to_string(line_no) + ", column " + column,
                        "expected a value in [" + FormatValue(lo) + ", " + FormatValue(hi) + "], found " +
                            FormatValue(value));
  };
  range("p_g", r.p_g, 0.0, 1.0);
  if (!std::isnan(r.good_fraction)) range("good_fraction", r.good_fraction, 0.0, 1.0);
  if (!std::isfinite(r.score))
    throw FormatError(path, "line " + std::to_string(line_no) + ", column score", "expected a finite number");
  range("trial", r.trial, 0, 100000);
  range("touches", r.touches, 0, 20);
  for (const auto& [column, count] : {std::pair<const char*, int>{"hypotheses", r.hypotheses},
                                      {"after_s5", r.after_s5},
                                      {"after_s5_skeleton", r.after_s5_skeleton},
                                      {"after_s5_surface", r.after_s5_surface},
                                      {"after_s5_top", r.after_s5_top}})
    range(column, count, 0, 1e9);
  if (!r.second_look.empty() && r.second_look != "used" && r.second_look != "first" &&
      r.second_look != "failed") {
    throw FormatError(path, "line " + std::to_string(line_no) + ", column second_look",
                      "expected nothing, used, first or failed, found '" + r.second_look + "'");
  }
  return r;
}

using Key = std::tuple<std::string, int, int>;  // object, trial, touches

void AppendDurably(const fs::path& path, const std::string& bytes) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw IoError(path, "cannot open for appending");
  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t w = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (w <= 0) {
      ::close(fd);
      throw IoError(path, "cannot append (disk full?)");
    }
    written += static_cast<std::size_t>(w);
  }
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

std::vector<TrialRow> ReadTrials(const fs::path& path) {
  bool partial = false;
  const std::vector<std::string> lines = ReadLines(path, &partial);
  if (lines.empty() || lines[0] != kTrialsHeader)
    throw FormatError(path, "line 1", "expected the header '" + std::string(kTrialsHeader) + "'");
  std::vector<TrialRow> rows;
  for (std::size_t i = 1; i < lines.size(); ++i) rows.push_back(ParseRow(path, i + 1, lines[i]));
  return rows;
}

RunReport RunEvaluation(const Evaluator& evaluator, const std::vector<EvalObject>& objects,
                        const sim::ObjectLibrary::Options& library, const fs::path& out_dir,
                        const ThreadPool* pool, const std::function<void(const Progress&)>& progress) {
  const Evaluator::Options& o = evaluator.options();
  const auto t0 = std::chrono::steady_clock::now();
  if (objects.empty()) throw InvalidArgument("RunEvaluation: no objects");
  std::set<std::string> names;
  for (const EvalObject& obj : objects) {
    if (!names.insert(obj.name).second)
      throw InvalidArgument("RunEvaluation: two objects are named '" + obj.name + "'; names must be unique");
  }
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw IoError(out_dir, "cannot create the folder: " + ec.message());

  // The configuration that decides the rows: a folder made with another one cannot be resumed.
  nlohmann::ordered_json config;
  config["format"] = "vhgrasp.eval_config/1";
  config["hand"] = evaluator.hand().name();
  config["wrist_lift_m"] = evaluator.hand().wrist_lift_m();  // a hand file of the same name may differ in it
  config["seed"] = o.seed;
  std::vector<std::string> method_names;
  for (Method m : o.methods) method_names.emplace_back(ToString(m));
  config["methods"] = method_names;
  config["success_p_g"] = o.success_p_g;
  config.update(internal::RowOptionsJson(o));
  if (std::find(o.methods.begin(), o.methods.end(), Method::kNetwork) != o.methods.end())
    config["model_sha256"] = o.model_sha256;
  const fs::path config_path = out_dir / "config.json";
  const std::string config_text = config.dump(2) + "\n";
  if (fs::exists(config_path, ec)) {
    std::ifstream in(config_path);
    std::stringstream ss;
    ss << in.rdbuf();
    if (ss.str() != config_text) {
      // Name the options that differ (every one, the folder's value first); a config.json that is not
      // this format's object is shown as it is.
      std::string differ =
          internal::DescribeDifferences(nlohmann::json::parse(ss.str(), nullptr, false), config);
      if (differ.empty()) differ = "config.json: " + OneLine(ss.str(), 400);
      throw IoError(out_dir, "holds an evaluation made with other options (" + differ +
                                 "); use another --out folder, or delete this one to start over");
    }
  }

  // Resume: keep complete trials, drop what a killed run left half-written.
  const fs::path trials_path = out_dir / "trials.csv";
  const fs::path timings_path = out_dir / "timings.csv";
  std::map<Key, std::vector<TrialRow>> done;
  std::vector<Key> done_order;
  if (fs::exists(trials_path, ec)) {
    bool partial = false;
    const std::vector<std::string> lines = ReadLines(trials_path, &partial);
    if (lines.empty() || lines[0] != kTrialsHeader)
      throw FormatError(trials_path, "line 1", "expected the header '" + std::string(kTrialsHeader) + "'");
    std::map<Key, std::vector<TrialRow>> groups;
    std::vector<Key> order;
    for (std::size_t i = 1; i < lines.size(); ++i) {
      TrialRow row = ParseRow(trials_path, i + 1, lines[i]);
      const Key key{row.object, row.trial, row.touches};
      if (!groups.count(key)) order.push_back(key);
      groups[key].push_back(std::move(row));
    }
    for (const Key& key : order) {
      const std::vector<TrialRow>& g = groups[key];
      bool complete = g.size() == o.methods.size();
      for (std::size_t k = 0; complete && k < g.size(); ++k) complete = g[k].method == method_names[k];
      if (complete) {
        done[key] = g;
        done_order.push_back(key);
      }
    }
  }
  std::map<Key, std::string> timing_text;
  if (fs::exists(timings_path, ec)) {
    const std::vector<std::string> lines = ReadLines(timings_path, nullptr);
    for (std::size_t i = 1; i < lines.size(); ++i) {
      const auto f = SplitCsv(lines[i]);
      if (!f || f->size() != 5) continue;  // a timing row cut short: timings are informative only
      const Key key{(*f)[0], ParseInt(timings_path, i + 1, "trial", (*f)[1]),
                    ParseInt(timings_path, i + 1, "touches", (*f)[2])};
      if (done.count(key)) timing_text[key] += lines[i] + "\n";
    }
  }
  const auto rewrite = [&](const std::vector<Key>& order) {
    std::string trials = std::string(kTrialsHeader) + "\n";
    std::string timings = std::string(kTimingsHeader) + "\n";
    for (const Key& key : order) {
      for (const TrialRow& row : done.at(key)) trials += FormatRow(row);
      if (timing_text.count(key)) timings += timing_text.at(key);
    }
    io::WriteBytesAtomically(trials_path, trials);
    io::WriteBytesAtomically(timings_path, timings);
  };
  rewrite(done_order);
  io::WriteBytesAtomically(config_path, config_text);

  // The work, in the final order.
  struct Work {
    std::size_t object;
    int trial;
    int touches;
  };
  std::vector<Key> all;
  std::vector<Work> pending;
  for (std::size_t oi = 0; oi < objects.size(); ++oi) {
    for (int t = 0; t < o.trials; ++t) {
      for (int k : o.touches) {
        const Key key{objects[oi].name, t, k};
        all.push_back(key);
        if (!done.count(key)) pending.push_back({oi, t, k});
      }
    }
  }
  RunReport report;
  report.trials_total = static_cast<long long>(all.size());
  report.trials_resumed = report.trials_total - static_cast<long long>(pending.size());

  std::mutex mutex;  // guards the files, `done`, the object cache and progress
  // Every object is loaded before the first trial: a broken mesh stops the run before anything ran, naming
  // the file. Rows carry the object's given name (a manifest's `name`, else the file's stem).
  std::map<std::size_t, std::shared_ptr<const sim::SimObject>> cache;
  for (std::size_t oi = 0; oi < objects.size(); ++oi) {
    bool needed = false;
    for (const auto& w : pending) needed = needed || w.object == oi;
    if (!needed) continue;
    sim::ObjectLibrary::Options lo = library;
    if (objects[oi].scale > 0.0) lo.scale = objects[oi].scale;
    auto obj = std::make_shared<sim::SimObject>(sim::ObjectLibrary(lo).Load(objects[oi].file));
    obj->name = objects[oi].name;
    cache[oi] = std::move(obj);
  }
  const auto object_of = [&](std::size_t oi) { return cache.at(oi); };
  // One puller per worker takes the next pending trial (trials differ in cost by 50×: a fixed schedule
  // would leave workers idle); the rows do not depend on which worker ran a trial. A trial run inside a
  // puller runs its stages on that worker alone (the pool's nested loops); a lone trial gets the pool.
  const int workers = static_cast<int>(std::min<long long>(
      detail::Workers(pool), static_cast<long long>(std::max<std::size_t>(1, pending.size()))));
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  const auto work = [&] {
    try {
      while (!stop) {
        const std::size_t i = next.fetch_add(1);
        if (i >= pending.size()) return;
        const Work& item = pending[i];
        const auto object = object_of(item.object);
        TrialResult result = evaluator.RunTrial(*object, item.trial, item.touches, pool);
        std::lock_guard<std::mutex> lock(mutex);
        const Key key{object->name, item.trial, item.touches};
        // Timings first: a trial whose rows are in trials.csv is done; its timing rows are best effort.
        const std::string t = FormatTimings(result.timings);
        AppendDurably(timings_path, t);
        std::string rows;
        for (const TrialRow& row : result.rows) rows += FormatRow(row);
        AppendDurably(trials_path, rows);
        done[key] = std::move(result.rows);
        timing_text[key] = t;
        ++report.trials_run;
        if (progress) {
          Progress p;
          p.done = report.trials_resumed + report.trials_run;
          p.total = report.trials_total;
          p.run_here = report.trials_run;
          p.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          progress(p);
        }
      }
    } catch (...) {
      stop = true;  // the other pullers take no new trial; the loop rethrows the first error
      throw;
    }
  };
  // A lone puller runs on the calling thread, outside any loop of the pool, so its stages get the pool.
  detail::ParallelFor(pool, workers, [&](int, long long) { work(); });
  // Everything done: the fixed order, whatever the thread count and however often the run was resumed.
  rewrite(all);
  std::vector<TrialRow> rows;
  for (const Key& key : all) rows.insert(rows.end(), done.at(key).begin(), done.at(key).end());
  std::vector<std::string> object_order;
  for (const EvalObject& obj : objects) object_order.push_back(obj.name);
  io::WriteBytesAtomically(out_dir / "summary.md", Summarize(rows, object_order, method_names));
  report.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

// ---------------------------------------------------------------------------------------------------------
// Summary

std::pair<double, double> WilsonInterval(long long k, long long n, double z) {
  if (n <= 0) return {0.0, 1.0};
  const double p = static_cast<double>(k) / static_cast<double>(n);
  const double nn = static_cast<double>(n);
  const double z2 = z * z;
  const double centre = (p + z2 / (2 * nn)) / (1 + z2 / nn);
  const double half = z * std::sqrt(p * (1 - p) / nn + z2 / (4 * nn * nn)) / (1 + z2 / nn);
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

std::string Summarize(const std::vector<TrialRow>& rows, const std::vector<std::string>& object_order,
                      const std::vector<std::string>& method_order) {
  struct Tally {
    long long n = 0, k = 0;
    double p_g_sum = 0.0;
    long long good_n = 0;
    double good_sum = 0.0;
    void Add(const TrialRow& r) {
      ++n;
      k += r.success ? 1 : 0;
      p_g_sum += r.p_g;
      if (!std::isnan(r.good_fraction)) {
        ++good_n;
        good_sum += r.good_fraction;
      }
    }
  };
  std::set<int> touch_set;
  for (const TrialRow& r : rows) touch_set.insert(r.touches);
  const std::vector<int> touches(touch_set.begin(), touch_set.end());
  std::map<std::tuple<int, std::string, std::string>, Tally> tally;   // touches, object ("" = all), method
  std::map<std::pair<std::string, std::string>, long long> failures;  // method, stage
  for (const TrialRow& r : rows) {
    tally[{r.touches, r.object, r.method}].Add(r);
    tally[{r.touches, "", r.method}].Add(r);
    if (!r.failure_stage.empty()) ++failures[{r.method, r.failure_stage}];
  }
  const auto pct = [](double v) {
    std::ostringstream o;
    o << std::fixed << std::setprecision(0) << 100.0 * v;
    return o.str();
  };
  const auto cell = [&](const Tally& t) {
    const auto [lo, hi] = WilsonInterval(t.k, t.n);
    std::ostringstream o;
    o << pct(t.n ? static_cast<double>(t.k) / t.n : 0.0) << " % (" << t.k << "/" << t.n << ", " << pct(lo)
      << "–" << pct(hi) << "), P_G " << std::fixed << std::setprecision(2) << (t.n ? t.p_g_sum / t.n : 0.0);
    return o.str();
  };
  std::ostringstream o;
  o << "# Evaluation summary\n\n";
  o << "Success: the method's top grasp reaches P_G ≥ the threshold on the true mesh. Cells: success rate "
       "(successes/trials, Wilson 95 % interval), then the mean P_G of the picks. A scene that failed before "
       "S6 counts as a failure of every method.\n";
  for (int k : touches) {
    o << "\n## " << k << " touch" << (k == 1 ? "" : "es") << "\n\n| object |";
    for (const std::string& m : method_order) o << " " << m << " |";
    o << "\n|---|";
    for (std::size_t i = 0; i < method_order.size(); ++i) o << "---|";
    o << "\n";
    std::vector<std::string> objects = object_order;
    objects.push_back("");
    for (const std::string& obj : objects) {
      if (!obj.empty() && !tally.count({k, obj, method_order.front()})) continue;
      o << "| " << (obj.empty() ? "**all**" : obj) << " |";
      for (const std::string& m : method_order) {
        auto it = tally.find({k, obj, m});
        o << " " << (it == tally.end() ? "–" : cell(it->second)) << " |";
      }
      o << "\n";
    }
    // The failure ratio of every method to the first (the paper: ~7× fewer failures for the network).
    const Tally& first = tally[{k, "", method_order.front()}];
    for (std::size_t i = 1; i < method_order.size(); ++i) {
      const Tally& t = tally[{k, "", method_order[i]}];
      const long long f0 = first.n - first.k, f1 = t.n - t.k;
      o << "\nFailures, " << method_order.front() << " : " << method_order[i] << " = " << f0 << " : " << f1;
      if (f1 > 0) o << " (" << std::fixed << std::setprecision(2) << static_cast<double>(f0) / f1 << "×)";
      o << ".";
    }
    for (const std::string& m : method_order) {
      const Tally& t = tally[{k, "", m}];
      if (t.good_n > 0) {
        o << "\nCandidates with P_G ≥ the threshold, mean over the " << t.good_n
          << " scenes that had candidates: " << pct(t.good_sum / t.good_n) << " %.";
      }
    }
    o << "\n";
  }
  // The estimate's candidates, each scene once: the rows of the first method that ranks them (true_mesh
  // rows count candidates of the true mesh).
  const std::string true_mesh(ToString(Method::kTrueMesh));
  std::string first_ranking;
  for (const std::string& m : method_order) {
    if (m != true_mesh) {
      first_ranking = m;
      break;
    }
  }
  // Over the scenes a perfect estimate could grasp: each method's success, the estimate's candidates.
  if (!first_ranking.empty() &&
      std::find(method_order.begin(), method_order.end(), true_mesh) != method_order.end()) {
    o << "\n## Over the scenes a perfect estimate could grasp\n\nThe scenes where `true_mesh` (S4 + S5 on "
         "the true mesh) found a grasp with P_G ≥ the threshold. In the others even the truth gave the "
         "planners no grasp that holds: mostly what the hand cannot grasp in that resting pose (the planners "
         "sample, so the estimate's candidates may still hold one there; the oracle's column counts only the "
         "scenes below).\n\n| touches | scenes |";
    for (const std::string& m : method_order)
      if (m != true_mesh) o << " " << m << " |";
    o << " ≥ 1 / ≥ 20 candidates |\n|---|---|";
    for (std::size_t i = 1; i < method_order.size(); ++i) o << "---|";
    o << "---|\n";
    for (int k : touches) {
      std::set<std::pair<std::string, int>> feasible;
      long long all = 0;
      for (const TrialRow& r : rows) {
        if (r.touches != k || r.method != true_mesh) continue;
        ++all;
        if (r.success) feasible.insert({r.object, r.trial});
      }
      std::map<std::string, long long> held;
      long long any = 0, twenty = 0;
      for (const TrialRow& r : rows) {
        if (r.touches != k || r.method == true_mesh || !feasible.count({r.object, r.trial})) continue;
        held[r.method] += r.success ? 1 : 0;
        if (r.method == first_ranking) {
          any += r.after_s5 >= 1 ? 1 : 0;
          twenty += r.after_s5 >= 20 ? 1 : 0;
        }
      }
      const auto n = static_cast<long long>(feasible.size());
      o << "| " << k << " | " << n << " of " << all << " |";
      for (const std::string& m : method_order) {
        if (m == true_mesh) continue;
        const auto [lo, hi] = WilsonInterval(held[m], n);
        o << " " << pct(n ? static_cast<double>(held[m]) / n : 0.0) << " % (" << held[m] << "/" << n << ", "
          << pct(lo) << "–" << pct(hi) << ") |";
      }
      o << " " << any << " / " << twenty << " |\n";
    }
  }
  // Where the candidates come from (each scene once).
  {
    long long scenes = 0, any = 0, twenty = 0;
    std::map<std::string, long long> looks;                          // second look: "used", "first", "failed"
    std::map<std::string, std::pair<long long, long long>> planner;  // scenes contributing, candidates
    for (const TrialRow& r : rows) {
      if (r.method != first_ranking) continue;
      ++scenes;
      if (!r.second_look.empty()) ++looks[r.second_look];
      any += r.after_s5 >= 1 ? 1 : 0;
      twenty += r.after_s5 >= 20 ? 1 : 0;
      for (const auto& [name, n] : {std::pair<std::string, int>{"skeleton", r.after_s5_skeleton},
                                    {"surface", r.after_s5_surface},
                                    {"top", r.after_s5_top}}) {
        planner[name].first += n > 0 ? 1 : 0;
        planner[name].second += n;
      }
    }
    if (scenes > 0) {
      o << "\n## Candidates after S5 (every touch count)\n\n"
        << any << " of " << scenes << " scenes have at least one candidate, " << twenty
        << " at least 20.\n\n| planner | scenes it "
        << "contributed to | candidates |\n|---|---|---|\n";
      for (const auto& [name, counts] : planner)
        o << "| " << name << " | " << counts.first << " | " << counts.second << " |\n";
      const long long taken = looks["used"] + looks["first"] + looks["failed"];
      if (taken > 0) {
        o << "\nThe second look (S1 with free space at the object's foot, S3 refitted, S4 + S5 again, where "
             "S5 kept too few candidates): taken in "
          << taken << " of " << scenes << " scenes; its candidates were used in " << looks["used"];
        if (looks["failed"] > 0) o << "; it failed in " << looks["failed"];
        o << ".\n";
      }
    }
  }
  o << "\n## Where scenes failed (rows of each method, all touch counts)\n\n| method | stage | rows "
       "|\n|---|---|---|\n";
  for (const auto& [key, count] : failures)
    o << "| " << key.first << " | " << key.second << " | " << count << " |\n";
  if (failures.empty()) o << "| – | – | 0 |\n";
  if (touches.size() > 1) {
    for (const std::string& m : method_order) {
      o << "\n## " << m << ": success % by touches (the paper's Table I)\n\n| object |";
      for (int k : touches) o << " " << k << " |";
      o << "\n|---|";
      for (std::size_t i = 0; i < touches.size(); ++i) o << "---|";
      o << "\n";
      std::vector<std::string> objects = object_order;
      objects.push_back("");
      for (const std::string& obj : objects) {
        o << "| " << (obj.empty() ? "**mean**" : obj) << " |";
        for (int k : touches) {
          auto it = tally.find({k, obj, m});
          o << " "
            << (it == tally.end() || it->second.n == 0
                    ? "–"
                    : pct(static_cast<double>(it->second.k) / it->second.n))
            << " |";
        }
        o << "\n";
      }
    }
  }
  return o.str();
}

namespace internal {

nlohmann::ordered_json RowOptionsJson(const Evaluator::Options& o) {
  nlohmann::ordered_json config;
  config["perturbations"] = o.truth.perturbations;
  config["position_range_m"] = o.truth.position_range_m;
  config["rotation_range_deg"] = o.truth.rotation_range_deg;
  config["hypotheses"] = o.pipeline.hypotheses;
  config["max_closings"] = o.pipeline.surface.max_closings;
  config["extra_closings"] = o.pipeline.surface.extra_closings;
  config["enough_grasps"] = o.pipeline.surface.enough_grasps;
  config["segmentation"] = std::string(perception::ToString(o.pipeline.segmenter.segmentation));
  config["free_space_points"] = o.pipeline.segmenter.free_space_points;
  config["free_space_foot_points"] = o.pipeline.segmenter.free_space_foot_points;
  config["free_space_rows"] = o.pipeline.exploration.gpis.free_space_rows;
  config["free_space_margin_m"] = o.pipeline.exploration.gpis.free_space_margin_m;
  config["symmetry"] = o.pipeline.segmenter.symmetry;
  config["retry_below_candidates"] = o.pipeline.retry_below_candidates;
  config["retry_foot_points"] = o.pipeline.retry_foot_points;
  config["refine_fraction"] = o.pipeline.surface.refine_fraction;
  config["roll_samples"] = o.pipeline.surface.roll_samples;
  config["top_fraction"] = o.pipeline.surface.top_fraction;
  config["min_quality"] = o.pipeline.trial.min_quality;
  config["max_attempts"] = o.pipeline.surface.max_attempts;
  config["adaptive_top_fraction"] = o.pipeline.surface.adaptive_top_fraction;
  config["top_tilt_max_deg"] = o.pipeline.surface.top_tilt_max_deg;
  config["preshapes"] = o.pipeline.surface.preshapes;
  config["retreat_m"] = o.pipeline.trial.execution.retreat_m;
  config["interval_m"] = o.pipeline.skeleton.interval_m;
  config["planning_max_faces"] = o.pipeline.planning_max_faces;
  config["resolution_m"] = o.pipeline.meshing.resolution_m;
  config["reach_cone_deg"] = o.pipeline.filter.reach_cone_deg;
  config["max_approach_elevation_deg"] = o.pipeline.filter.max_approach_elevation_deg;
  config["table_clearance_m"] = o.pipeline.filter.table_clearance_m;
  config["planners"] = std::string(o.pipeline.use_skeleton_planner ? "skeleton" : "") +
                       (o.pipeline.use_skeleton_planner && o.pipeline.use_surface_planner ? "," : "") +
                       (o.pipeline.use_surface_planner ? "surface" : "");
  config["hand_sha256"] = o.hand_sha256;
  return config;
}

std::string DescribeDifferences(const nlohmann::json& there, const nlohmann::ordered_json& here_ordered) {
  std::string differ;
  if (!there.is_object()) return differ;
  // Compared as the same type, so that objects inside print their keys in the same (sorted) order.
  const nlohmann::json here = nlohmann::json::parse(here_ordered.dump());
  std::set<std::string> keys;
  for (const auto& [k, v] : there.items()) keys.insert(k);
  for (const auto& [k, v] : here.items()) keys.insert(k);
  for (const std::string& k : keys) {
    const std::string was = there.contains(k) ? there[k].dump() : "(none)";
    const std::string now = here.contains(k) ? here[k].dump() : "(none)";
    if (was != now)
      differ += (differ.empty() ? "" : ", ") + ("\"" + k + "\" " + was + " there, " + now + " here");
  }
  return differ;
}

}  // namespace internal

}  // namespace vhgrasp::eval
