#include "vhgrasp/datagen/dataset.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <unordered_set>

#include "core/parallel.hpp"
#include "eval/config.hpp"
#include "io/json_read.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/random.hpp"
#include "vhgrasp/features/voxel_view.hpp"
#include "vhgrasp/io/atomic_write.hpp"
#include "vhgrasp/io/file_hash.hpp"
#include "vhgrasp/scoring/grasp_views.hpp"

namespace vhgrasp::datagen {
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

std::string_view ToString(Part part) { return part == Part::kTrain ? "train" : "validation"; }

Part ParsePart(std::string_view text) {
  if (text == "train") return Part::kTrain;
  if (text == "validation") return Part::kValidation;
  throw InvalidArgument("data set part '" + std::string(text) + "': expected train or validation");
}

std::vector<DatasetObject> SelectPart(const std::vector<DatasetObject>& objects,
                                      const eval::ObjectSplit& split, Part part) {
  if (part == Part::kValidation) {
    std::vector<eval::EvalObject> plain;
    for (const DatasetObject& o : objects) plain.push_back(o.object);
    const std::vector<eval::EvalObject> kept = eval::SelectValidation(plain, split);
    std::vector<DatasetObject> out;
    for (const DatasetObject& o : objects) {
      for (const eval::EvalObject& k : kept) {
        if (k.name == o.object.name && k.file == o.object.file) out.push_back(o);
      }
    }
    return out;
  }
  std::vector<std::string> refused;
  for (const DatasetObject& o : objects) {
    const bool listed =
        std::find(split.validation.begin(), split.validation.end(), o.object.name) != split.validation.end();
    const bool validation_seed = o.object.generator_seed &&
                                 *o.object.generator_seed >= split.validation_seed_first &&
                                 *o.object.generator_seed <= split.validation_seed_last;
    if (listed || validation_seed) refused.push_back(o.object.name);
  }
  if (!refused.empty()) {
    std::string names;
    for (const std::string& n : refused) names += (names.empty() ? "" : ", ") + n;
    throw InvalidArgument("training data asked for validation objects of the split: " + names +
                          " (validation is by object: leave them out, or make a validation part)");
  }
  return objects;
}

void Options::Validate() const {
  if (scenes_per_shard < 1 || scenes_per_shard > 10000)
    throw InvalidArgument("datagen::Options::scenes_per_shard = " + std::to_string(scenes_per_shard) +
                          "; must be in [1, 10000]");
  if (touches_min < 0 || touches_max > 20 || touches_min > touches_max)
    throw InvalidArgument("datagen::Options: touches " + std::to_string(touches_min) + ":" +
                          std::to_string(touches_max) + "; need 0 <= touches_min <= touches_max <= 20");
  if (!(scale_jitter >= 0.0 && scale_jitter <= 0.5))
    throw InvalidArgument("datagen::Options::scale_jitter = " + FormatValue(scale_jitter) +
                          "; must be in [0, 0.5]");
  if (!(resized_largest_min_m >= 0.01 && resized_largest_max_m <= 1.0 &&
        resized_largest_min_m <= resized_largest_max_m))
    throw InvalidArgument("datagen::Options: resized largest side " + FormatValue(resized_largest_min_m) +
                          ":" + FormatValue(resized_largest_max_m) + " m; need 0.01 <= min <= max <= 1");
  if (!(resized_middle_max_aperture > 0.0 && resized_middle_max_aperture <= 2.0))
    throw InvalidArgument("datagen::Options::resized_middle_max_aperture = " +
                          FormatValue(resized_middle_max_aperture) + "; must be in (0, 2]");
  evaluation.Validate();
}

// ---------------------------------------------------------------------------------------------------------
// Hashes and .npy files

namespace {

/// A version 1.0 .npy header for a C-order array of dtype descr ("|u1", "<f4") and shape.
std::string NpyHeader(const std::string& descr, const std::vector<long long>& shape) {
  std::string dims;
  for (long long d : shape) dims += std::to_string(d) + ", ";
  if (shape.size() > 1)
    dims.resize(dims.size() - 2);
  else if (shape.size() == 1)
    dims.resize(dims.size() - 1);
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': (" + dims + "), }";
  const std::size_t unpadded = 10 + dict.size() + 1;  // magic(6) version(2) length(2) dict '\n'
  dict += std::string((64 - unpadded % 64) % 64, ' ') + "\n";
  std::string out("\x93NUMPY\x01\x00", 8);
  out += static_cast<char>(dict.size() & 0xff);
  out += static_cast<char>((dict.size() >> 8) & 0xff);
  return out + dict;
}

std::string Npy(const std::string& descr, const std::vector<long long>& shape, const void* data,
                std::size_t bytes) {
  std::string out = NpyHeader(descr, shape);
  out.append(static_cast<const char*>(data), bytes);
  return out;
}

void WritePlain(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw IoError(path, "cannot write");
}

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path, "cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string ShardName(long long shard) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "shard-%06lld", shard);
  return buf;
}

constexpr const char* kIdentityFile = "dataset.json";
constexpr const char* kArrays[] = {"views.npy", "pose.npy", "p_g.npy", "meta.jsonl"};
constexpr int kHistogramBins = 10;

/// The label histogram's bin edges, 0, 0.1, ..., 1 (shard.json and index.json).
Json HistogramEdges() {
  Json edges = Json::array();
  for (int b = 0; b <= kHistogramBins; ++b) edges.push_back(static_cast<double>(b) / kHistogramBins);
  return edges;
}

/// Channel 0 (GPIS mean, in [−1, 1]) and channel 1 (distance / clamp, in [0, 1]) as bytes.
std::uint8_t QuantizeMean(float f) {
  const double c = std::clamp(static_cast<double>(f), -1.0, 1.0);
  return static_cast<std::uint8_t>(std::lround((c + 1.0) * 127.5));
}
std::uint8_t QuantizeDistance(float v) {
  const double c = std::clamp(static_cast<double>(v), 0.0, 1.0);
  return static_cast<std::uint8_t>(std::lround(c * 255.0));
}

}  // namespace

constexpr std::size_t kPerChannel = static_cast<std::size_t>(features::VoxelView::kCells) *
                                    features::VoxelView::kCells * features::VoxelView::kCells;

void EncodeViews(const float* views, std::size_t n, std::uint8_t* out) {
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t base = i * features::VoxelView::kFloatsPerView;
    for (std::size_t k = 0; k < kPerChannel; ++k) {
      out[base + k] = QuantizeMean(views[base + k]);
      out[base + kPerChannel + k] = QuantizeDistance(views[base + kPerChannel + k]);
    }
  }
}

void DecodeViews(const std::uint8_t* bytes, std::size_t n, float* out) {
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t base = i * features::VoxelView::kFloatsPerView;
    for (std::size_t k = 0; k < kPerChannel; ++k) {
      out[base + k] = static_cast<float>(bytes[base + k] / 127.5 - 1.0);
      out[base + kPerChannel + k] = static_cast<float>(bytes[base + kPerChannel + k] / 255.0);
    }
  }
}

// ---------------------------------------------------------------------------------------------------------
// Generator

struct Generator::Impl {
  explicit Impl(const hand::HandModel& hand, const eval::Evaluator::Options& o) : evaluator(hand, o) {}
  eval::Evaluator evaluator;
  std::vector<std::string> sha256;            ///< per object file
  std::unordered_set<std::uint64_t> avoided;  ///< vhgrasp-eval's scene seeds (validation parts)
  std::string identity;
  /// Objects loaded on first use; a load error is kept as its message.
  struct Loaded {
    std::shared_ptr<const sim::SimObject> object;
    std::string error;
  };
  mutable std::mutex mutex;
  mutable std::map<int, Loaded> loaded;
};

namespace {

/// One scene's samples and what became of it.
struct SceneSamples {
  SceneSpec spec;
  std::string object;
  double scale = 0.0;  ///< file units to metres
  int touches_made = 0;
  std::string failure_stage, failure_reason;
  std::vector<std::uint8_t> views;
  std::vector<float> pose, p_g;
  std::vector<std::string> meta;
  Timings timings;
  long long samples() const { return static_cast<long long>(p_g.size()); }
};

}  // namespace

Generator::Generator(const hand::HandModel& hand, std::string hand_sha256, std::vector<DatasetObject> objects,
                     Options options)
    : hand_(hand), hand_sha256_(std::move(hand_sha256)), objects_(std::move(objects)), options_(options) {
  options_.Validate();
  if (objects_.empty()) throw InvalidArgument("datagen::Generator: no objects");
  std::set<std::string> names;
  for (const DatasetObject& o : objects_) {
    if (!names.insert(o.object.name).second)
      throw InvalidArgument("datagen::Generator: two objects are named '" + o.object.name + "'");
  }
  impl_ = std::make_unique<Impl>(hand, options_.evaluation);
  for (const DatasetObject& o : objects_) impl_->sha256.push_back(io::Sha256OfFile(o.object.file));
  if (options_.part == Part::kValidation) {
    for (std::uint64_t s = 1; s <= 10; ++s) {
      eval::Evaluator::Options eo = options_.evaluation;
      eo.seed = s;
      const eval::Evaluator e(hand, eo);
      for (const DatasetObject& o : objects_) {
        for (int t = 0; t < 1000; ++t) impl_->avoided.insert(e.SceneSeed(o.object.name, t));
      }
    }
  }
  Json id;
  id["format"] = "vhgrasp.dataset_spec/1";
  id["part"] = std::string(ToString(options_.part));
  id["seed"] = options_.seed;
  id["scenes_per_shard"] = options_.scenes_per_shard;
  id["touches"] = {options_.touches_min, options_.touches_max};
  id["scale_jitter"] = options_.scale_jitter;
  id["resized_largest_m"] = {options_.resized_largest_min_m, options_.resized_largest_max_m};
  id["resized_middle_max_aperture"] = options_.resized_middle_max_aperture;
  id["code_version"] = options_.code_version;
  id["hand"] = {{"name", hand_.name()}, {"sha256", hand_sha256_}};
  Json objs = Json::array();
  for (std::size_t i = 0; i < objects_.size(); ++i) {
    const DatasetObject& o = objects_[i];
    Json j = {{"name", o.object.name},
              {"sha256", impl_->sha256[i]},
              {"scale", o.object.scale},
              {"resized", o.resized}};
    objs.push_back(j);
  }
  id["objects"] = objs;
  id["success_p_g"] = options_.evaluation.success_p_g;
  eval::Evaluator::Options rows = options_.evaluation;
  rows.hand_sha256 = hand_sha256_;
  id["pipeline"] = eval::internal::RowOptionsJson(rows);
  impl_->identity = id.dump(2) + "\n";
}

Generator::~Generator() = default;

std::string Generator::IdentityJson() const { return impl_->identity; }

SceneSpec Generator::Scene(long long index) const {
  SceneSpec s;
  s.index = index;
  const std::uint64_t base = Rng(options_.seed, 0x6461746167656e31ULL).NextU64();  // "datagen1"
  std::uint64_t seed = Rng(base, static_cast<std::uint64_t>(index)).NextU64();
  for (std::uint64_t k = 1; impl_->avoided.count(seed) != 0; ++k) seed = Rng(seed, k).NextU64();
  s.seed = seed;
  Rng rng(seed, 0x6f626a656374ULL);  // "object"
  s.object = static_cast<int>(rng.UniformInt(0, static_cast<std::int64_t>(objects_.size()) - 1));
  s.touches = static_cast<int>(rng.UniformInt(options_.touches_min, options_.touches_max));
  s.scale_draw = rng.Uniform();
  return s;
}

void Generator::Prepare(const fs::path& dir, long long first, long long last) const {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw IoError(dir, "cannot create the folder: " + ec.message());
  const fs::path id_path = dir / kIdentityFile;
  if (fs::exists(id_path, ec)) {
    const std::string there = ReadAll(id_path);
    if (there != impl_->identity) {
      nlohmann::json a;
      try {
        a = io::detail::ParseBounded(there);
      } catch (const std::exception&) {
        a = nullptr;  // not this format: said below
      }
      const Json b = Json::parse(impl_->identity);
      std::string differ = eval::internal::DescribeDifferences(a, b);
      if (differ.empty()) differ = "dataset.json is not this format";
      if (differ.size() > 2000) differ = differ.substr(0, 1997) + "...";
      throw IoError(dir, "holds a data set made with other options, objects, hand or code (" + differ +
                             "); use another --out folder, or delete this one to start over");
    }
  } else {
    io::WriteBytesAtomically(id_path, impl_->identity);
  }
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(".tmp-shard-", 0) != 0) continue;
    long long shard = -1;
    try {
      shard = std::stoll(name.substr(11, 6));
    } catch (const std::exception&) {
      continue;
    }
    if (shard >= first && shard < last) fs::remove_all(entry.path(), ec);
  }
}

namespace {

/// The scene's scale: as-stored objects jittered, resized ones to the rule's size.
double SceneScale(const Options& o, const DatasetObject& d, const sim::SimObject& object, double draw,
                  double aperture_m) {
  if (!d.resized) return 1.0 - o.scale_jitter + 2.0 * o.scale_jitter * draw;
  std::array<double, 3> e = {object.extent_m.x(), object.extent_m.y(), object.extent_m.z()};
  std::sort(e.begin(), e.end());
  const double largest = o.resized_largest_min_m + (o.resized_largest_max_m - o.resized_largest_min_m) * draw;
  double s = largest / e[2];
  if (aperture_m > 0.0 && e[1] * s > o.resized_middle_max_aperture * aperture_m)
    s = o.resized_middle_max_aperture * aperture_m / e[1];
  return s;
}

}  // namespace

namespace {

SceneSamples RunScene(const Generator& g, const Generator::Impl& impl, const hand::HandModel& hand,
                      const SceneSpec& spec, const ThreadPool* pool) {
  const Options& o = g.options();
  const DatasetObject& d = g.objects()[static_cast<std::size_t>(spec.object)];
  SceneSamples r;
  r.spec = spec;
  r.object = d.object.name;
  std::shared_ptr<const sim::SimObject> object;
  {
    const auto t0 = std::chrono::steady_clock::now();
    std::lock_guard<std::mutex> lock(impl.mutex);
    auto it = impl.loaded.find(spec.object);
    if (it == impl.loaded.end()) {
      Generator::Impl::Loaded l;
      try {
        sim::ObjectLibrary::Options lo;
        lo.scale = d.object.scale > 0.0 ? d.object.scale : d.resized ? 1.0 : 0.0;
        auto loaded = std::make_shared<sim::SimObject>(sim::ObjectLibrary(lo).Load(d.object.file));
        loaded->name = d.object.name;
        l.object = std::move(loaded);
      } catch (const Error& e) {
        l.error = e.what();
      }
      it = impl.loaded.emplace(spec.object, std::move(l)).first;
      r.timings.Add("load",
                    std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    object = it->second.object;
    if (!object) {
      r.failure_stage = "load";
      r.failure_reason = it->second.error;
      return r;
    }
  }
  const double s = SceneScale(o, d, *object, spec.scale_draw, hand.aperture_m());
  r.scale = object->scale * s;
  sim::SceneSimulator::Options simo = o.evaluation.simulator;
  simo.table.scale_min = s;
  simo.table.scale_max = s;
  eval::SceneCandidates c = impl.evaluator.PlanScene(*object, spec.seed, spec.touches, pool, &simo);
  for (const auto& [stage, ms] : c.timings.entries()) r.timings.Add(stage, ms);
  if (c.perceived) r.touches_made = static_cast<int>(c.perceived->contacts_C.size());
  if (!c.failure_stage.empty()) {
    r.failure_stage = c.failure_stage;
    r.failure_reason = c.failure_reason;
    return r;
  }
  const std::vector<Grasp>& candidates = c.candidates();
  const std::size_t n = candidates.size();
  // The network's inputs, by the code S6 runs at inference.
  const auto t_views = std::chrono::steady_clock::now();
  std::vector<float> voxels(n * features::VoxelView::kFloatsPerView);
  r.pose.resize(n * features::VoxelView::kPoseFeatures);
  {
    const scoring::ScoringContext context{*c.plan.exploration.model, c.plan.mesh_W, c.plan.scene.object_W,
                                          c.plan.contacts_W};
    const scoring::GraspViews views(context, pool);
    views.Compute(candidates, voxels.data(), r.pose.data(), pool);
  }
  r.views.resize(voxels.size());
  EncodeViews(voxels.data(), n, r.views.data());
  r.timings.Add(
      "views", std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_views).count());
  // The labels: P_G with the nominal grasp's force closure and ε, each candidate's own seed (the oracle's).
  const auto t_labels = std::chrono::steady_clock::now();
  const eval::GroundTruth truth(c.perceived->scene);
  quality::GraspEvaluator::Options to = o.evaluation.truth;
  to.nominal_hull = true;
  std::vector<quality::GraspQuality> q(n);
  detail::ParallelFor(pool, static_cast<long long>(n), [&](int, long long i) {
    q[static_cast<std::size_t>(i)] =
        truth.Label(hand, to, spec.seed, eval::CandidateLabelStream(static_cast<std::size_t>(i)),
                    candidates[static_cast<std::size_t>(i)], c.plan.scene.T_CW, nullptr);
  });
  r.timings.Add(
      "labels",
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_labels).count());
  for (std::size_t i = 0; i < n; ++i) {
    const Grasp& gr = candidates[i];
    r.p_g.push_back(static_cast<float>(q[i].p_g));
    Json m;
    m["scene"] = spec.index;
    m["candidate"] = i;
    m["object"] = d.object.name;
    m["scale"] = r.scale;
    m["touches"] = r.touches_made;
    m["planner"] = gr.planner;
    m["preshape"] = gr.preshape;
    m["baseline_score"] = gr.quality;
    m["p_g"] = q[i].p_g;
    m["success"] = q[i].p_g >= o.evaluation.success_p_g;
    m["force_closure"] = q[i].force_closure;
    m["epsilon"] = q[i].epsilon;
    m["hand"] = hand.name();
    r.meta.push_back(m.dump());
  }
  return r;
}

}  // namespace

ShardReport Generator::WriteShard(long long shard, const fs::path& dir, const ThreadPool* pool) const {
  const auto t0 = std::chrono::steady_clock::now();
  ShardReport report;
  report.shard = shard;
  std::error_code ec;
  const fs::path final_dir = dir / ShardName(shard);
  if (fs::exists(final_dir / "shard.json", ec)) {
    report.skipped = true;
    try {
      const nlohmann::json j = nlohmann::json::parse(ReadAll(final_dir / "shard.json"));
      report.scenes = j.at("counts").at("scenes").get<long long>();
      report.samples = j.at("counts").at("samples").get<long long>();
      return report;
    } catch (const std::exception&) {
      report.skipped = false;  // unreadable: made again
    }
  }
  if (fs::exists(final_dir, ec)) fs::remove_all(final_dir, ec);
  const int k = options_.scenes_per_shard;
  std::vector<SceneSamples> scenes(static_cast<std::size_t>(k));
  detail::ParallelFor(pool, k, [&](int, long long j) {
    scenes[static_cast<std::size_t>(j)] = RunScene(*this, *impl_, hand_, Scene(shard * k + j), pool);
  });

  // Arrays in scene order.
  long long n = 0;
  for (const SceneSamples& s : scenes) n += s.samples();
  std::vector<std::uint8_t> views;
  std::vector<float> pose, p_g;
  std::string meta;
  views.reserve(static_cast<std::size_t>(n) * features::VoxelView::kFloatsPerView);
  std::map<std::string, long long> per_object, failures;
  std::vector<long long> histogram(kHistogramBins, 0);
  long long successes = 0, with_samples = 0;
  Json scene_list = Json::array();
  Json timing_list = Json::array();
  Timings total;
  for (const SceneSamples& s : scenes) {
    views.insert(views.end(), s.views.begin(), s.views.end());
    pose.insert(pose.end(), s.pose.begin(), s.pose.end());
    p_g.insert(p_g.end(), s.p_g.begin(), s.p_g.end());
    for (const std::string& line : s.meta) meta += line + "\n";
    if (s.samples() > 0) {
      ++with_samples;
      per_object[s.object] += s.samples();
    }
    for (float v : s.p_g) {
      ++histogram[static_cast<std::size_t>(
          std::clamp(static_cast<int>(v * kHistogramBins), 0, kHistogramBins - 1))];
      successes += v >= options_.evaluation.success_p_g ? 1 : 0;
    }
    if (!s.failure_stage.empty()) ++failures[s.failure_stage];
    Json sj = {{"index", s.spec.index},
               {"seed", s.spec.seed},
               {"object", s.object},
               {"scale", s.scale},
               {"touches_asked", s.spec.touches},
               {"touches", s.touches_made},
               {"samples", s.samples()},
               {"failure_stage", s.failure_stage},
               {"failure_reason", s.failure_reason}};
    scene_list.push_back(sj);
    Json tj;
    tj["index"] = s.spec.index;
    for (const auto& [stage, ms] : s.timings.entries()) {
      tj["ms"][stage] = ms;
      total.Add(stage, ms);
    }
    timing_list.push_back(tj);
  }
  constexpr long long kC = features::VoxelView::kCells;
  std::map<std::string, std::string> files;
  files["views.npy"] = Npy("|u1", {n, 2, kC, kC, kC}, views.data(), views.size());
  files["pose.npy"] =
      Npy("<f4", {n, features::VoxelView::kPoseFeatures}, pose.data(), pose.size() * sizeof(float));
  files["p_g.npy"] = Npy("<f4", {n}, p_g.data(), p_g.size() * sizeof(float));
  files["meta.jsonl"] = meta;

  Json sj;
  sj["format"] = "vhgrasp.shard/1";
  sj["shard"] = shard;
  sj["part"] = std::string(ToString(options_.part));
  sj["hand"] = {{"name", hand_.name()}, {"sha256", hand_sha256_}};
  sj["code_version"] = options_.code_version;
  sj["dataset_sha256"] = io::Sha256Of(impl_->identity);
  sj["seed"] = options_.seed;
  sj["scene_range"] = {shard * k, shard * k + k};
  sj["counts"] = {
      {"scenes", k}, {"scenes_with_samples", with_samples}, {"samples", n}, {"successes", successes}};
  Json fj = Json::object();
  for (const auto& [stage, count] : failures) fj[stage] = count;
  sj["failures_by_stage"] = fj;
  sj["label_histogram"] = {{"edges", HistogramEdges()}, {"counts", histogram}};
  Json pj = Json::object();
  for (const auto& [name, count] : per_object) pj[name] = count;
  sj["samples_per_object"] = pj;
  sj["encoding"] = {
      {"views",
       "uint8 (n, 2, 32, 32, 32); channel 0: GPIS mean f = q / 127.5 - 1 (clamped to [-1, 1]); "
       "channel 1: distance to the nearest observed point d_m = q / 255 * " +
           FormatValue(scoring::GraspViews::ViewOptions().distance_clamp_m) + " (clamped)"},
      {"pose", "float32 (n, 12): T_OG's top three rows, row-major (features::VoxelView::PoseFeatures)"},
      {"p_g", "float32 (n,): P_G on the true mesh"},
      {"meta", "one JSON object per sample, in array order"}};
  sj["scenes"] = scene_list;
  Json hashes = Json::object();
  for (const auto& [name, bytes] : files) hashes[name] = io::Sha256Of(bytes);
  sj["files"] = hashes;

  // Written in a temporary folder, renamed when complete: a shard is there whole or not at all.
  const fs::path tmp = dir / (".tmp-" + ShardName(shard) + "-" + std::to_string(::getpid()));
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp, ec);
  if (ec) throw IoError(tmp, "cannot create: " + ec.message());
  for (const auto& [name, bytes] : files) WritePlain(tmp / name, bytes);
  WritePlain(tmp / "shard.json", sj.dump(2) + "\n");
  report.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  Json timings;
  timings["wall_s"] = report.wall_s;
  Json tt = Json::object();
  for (const auto& [stage, ms] : total.entries()) tt[stage] = ms;
  timings["total_ms"] = tt;
  timings["scenes"] = timing_list;
  WritePlain(tmp / "timings.json", timings.dump(1) + "\n");
  fs::rename(tmp, final_dir, ec);
  if (ec) {
    fs::remove_all(tmp, ec);
    throw IoError(final_dir, "cannot rename the finished shard into place");
  }
  report.scenes = k;
  report.samples = n;
  return report;
}

RunReport Run(const Generator& generator, long long first, long long last, const fs::path& dir,
              const ThreadPool* pool, const std::function<void(const Progress&)>& progress) {
  if (first < 0 || last < first)
    throw InvalidArgument("datagen::Run: shards " + std::to_string(first) + ":" + std::to_string(last) +
                          "; need 0 <= first <= last");
  const auto t0 = std::chrono::steady_clock::now();
  generator.Prepare(dir, first, last);
  RunReport report;
  Progress p;
  p.shards_total = last - first;
  for (long long s = first; s < last; ++s) {
    const ShardReport r = generator.WriteShard(s, dir, pool);
    ++report.shards;
    report.shards_skipped += r.skipped ? 1 : 0;
    if (!r.skipped) {
      report.samples_run += r.samples;
      p.scenes_run_here += r.scenes;
      p.samples_run_here += r.samples;
    }
    ++p.shards_done;
    p.samples_done += r.samples;
    p.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (progress) progress(p);
  }
  report.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

// ---------------------------------------------------------------------------------------------------------
// Index

namespace {

/// The shape in a .npy header; empty when the file is not a version 1 .npy of that descr.
std::vector<long long> NpyShape(const std::string& bytes, const std::string& descr, std::size_t item) {
  if (bytes.size() < 10 || bytes.compare(0, 8, std::string("\x93NUMPY\x01\x00", 8)) != 0) return {};
  const std::size_t len = static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
  if (bytes.size() < 10 + len) return {};
  const std::string dict = bytes.substr(10, len);
  if (dict.find("'descr': '" + descr + "'") == std::string::npos) return {};
  const std::size_t a = dict.find("'shape': ("), b = dict.find(')', a);
  if (a == std::string::npos || b == std::string::npos) return {};
  std::vector<long long> shape;
  std::stringstream ss(dict.substr(a + 10, b - a - 10));
  std::string part;
  long long count = 1;
  while (std::getline(ss, part, ',')) {
    if (part.find_first_not_of(' ') == std::string::npos) continue;
    shape.push_back(std::stoll(part));
    count *= shape.back();
  }
  if (bytes.size() != 10 + len + static_cast<std::size_t>(count) * item) return {};
  return shape;
}

/// Why a shard folder is not a complete shard; empty when it is. Fills j with its shard.json.
std::string CheckShard(const fs::path& d, nlohmann::json& j) {
  std::error_code ec;
  if (!fs::exists(d / "shard.json", ec)) return "no shard.json";
  try {
    j = nlohmann::json::parse(ReadAll(d / "shard.json"));
    if (j.at("format") != "vhgrasp.shard/1") return "shard.json: not vhgrasp.shard/1";
    const long long n = j.at("counts").at("samples").get<long long>();
    for (const char* name : kArrays) {
      const std::string bytes = ReadAll(d / name);
      if (io::Sha256Of(bytes) != j.at("files").at(name).get<std::string>())
        return std::string(name) + ": hash differs";
      const std::string f = name;
      std::vector<long long> shape;
      if (f == "views.npy") shape = NpyShape(bytes, "|u1", 1);
      if (f == "pose.npy") shape = NpyShape(bytes, "<f4", 4);
      if (f == "p_g.npy") shape = NpyShape(bytes, "<f4", 4);
      if (f != "meta.jsonl" && (shape.empty() || shape[0] != n))
        return f + ": shape does not hold the samples";
      if (f == "meta.jsonl" && std::count(bytes.begin(), bytes.end(), '\n') != n)
        return "meta.jsonl: line count";
    }
  } catch (const std::exception& e) {
    return std::string("unreadable: ") + e.what();
  }
  return "";
}

}  // namespace

IndexReport WriteIndex(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir / kIdentityFile, ec))
    throw IoError(dir, "holds no dataset.json: not a data set folder");
  const nlohmann::json spec = io::detail::ParseJson(ReadAll(dir / kIdentityFile), dir / kIdentityFile);
  IndexReport report;
  std::vector<fs::path> shards;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_directory() && name.rfind("shard-", 0) == 0) shards.push_back(entry.path());
  }
  std::sort(shards.begin(), shards.end());
  Json list = Json::array();
  std::map<std::string, long long> per_object;
  std::vector<long long> histogram(kHistogramBins, 0);
  long long successes = 0;
  std::map<std::string, long long> failures;
  for (const fs::path& d : shards) {
    nlohmann::json j;
    const std::string why = CheckShard(d, j);
    const long long index = std::stoll(d.filename().string().substr(6));
    if (!why.empty()) {
      fs::remove_all(d, ec);
      report.removed.push_back(index);
      continue;
    }
    ++report.shards;
    const long long n = j["counts"]["samples"].get<long long>();
    report.samples += n;
    report.scenes += j["counts"]["scenes"].get<long long>();
    successes += j["counts"]["successes"].get<long long>();
    for (int b = 0; b < kHistogramBins; ++b)
      histogram[static_cast<std::size_t>(b)] += j["label_histogram"]["counts"][b].get<long long>();
    for (const auto& [name, count] : j["samples_per_object"].items())
      per_object[name] += count.get<long long>();
    for (const auto& [stage, count] : j["failures_by_stage"].items())
      failures[stage] += count.get<long long>();
    list.push_back({{"shard", index},
                    {"folder", d.filename().string()},
                    {"part", j["part"]},
                    {"scenes", j["counts"]["scenes"]},
                    {"samples", n},
                    {"files", j["files"]}});
  }
  Json index;
  index["format"] = "vhgrasp.dataset/1";
  index["part"] = spec["part"];
  index["hand"] = spec["hand"];
  index["code_version"] = spec["code_version"];
  index["dataset_sha256"] = io::Sha256Of(ReadAll(dir / kIdentityFile));
  index["totals"] = {{"shards", report.shards},
                     {"scenes", report.scenes},
                     {"samples", report.samples},
                     {"objects_with_samples", per_object.size()}};
  index["label_balance"] = {
      {"success_p_g", spec["success_p_g"]},
      {"successes", successes},
      {"success_fraction", report.samples > 0 ? static_cast<double>(successes) / report.samples : 0.0},
      {"histogram_edges", HistogramEdges()},
      {"histogram_counts", histogram}};
  Json fj = Json::object();
  for (const auto& [stage, count] : failures) fj[stage] = count;
  index["failed_scenes_by_stage"] = fj;
  Json pj = Json::object();
  for (const auto& [name, count] : per_object) pj[name] = count;
  index["samples_per_object"] = pj;
  index["shards"] = list;
  io::WriteBytesAtomically(dir / "index.json", index.dump(2) + "\n");

  std::ostringstream md;
  md << "# vhgrasp data set (" << spec["part"].get<std::string>() << ", hand "
     << spec["hand"]["name"].get<std::string>() << ")\n\n"
     << "Made by vhgrasp-datagen (code " << spec["code_version"].get<std::string>() << "). " << report.shards
     << " complete shards, " << report.scenes << " scenes, " << report.samples << " labelled grasps ("
     << successes << " with P_G >= " << spec["success_p_g"].dump() << ").\n\n"
     << "- `dataset.json`: what made it (options, objects and hand with their SHA-256); a rerun with other "
        "options is refused.\n"
     << "- `index.json`: the complete shards, their file hashes, totals, label balance, samples per object.\n"
     << "- `shard-NNNNNN/`: `views.npy` uint8 (n, 2, 32, 32, 32), `pose.npy` float32 (n, 12), `p_g.npy` "
        "float32 (n,), `meta.jsonl` (one line per sample), `shard.json` (counts, failures, the views' "
        "decoding, hashes), `timings.json` (time per stage; the only file that differs between runs).\n\n"
     << "```python\nimport numpy as np\nv = np.load('shard-000000/views.npy', mmap_mode='r')\n"
        "mean = v[:, 0] / 127.5 - 1.0           # GPIS mean, [-1, 1]\n"
        "dist_m = v[:, 1] / 255.0 * 0.15         # distance to the nearest observed point\n"
        "p_g = np.load('shard-000000/p_g.npy', mmap_mode='r')\n```\n";
  io::WriteBytesAtomically(dir / "README.md", md.str());
  return report;
}

}  // namespace vhgrasp::datagen
