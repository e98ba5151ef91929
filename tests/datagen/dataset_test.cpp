// datagen: the views' encoding against its tolerances, scene draws, and small data sets that must come out
// byte for byte the same on 1 and 2 threads and in any order of shards, refuse other options, and be found
// damaged by the index.
#include "vhgrasp/datagen/dataset.hpp"
#include "vhgrasp/io/file_hash.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "sim_util.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/random.hpp"
#include "vhgrasp/features/voxel_view.hpp"

namespace vhgrasp::datagen {
namespace {

namespace fs = std::filesystem;
using testing::ExpectThrowWith;

const hand::HandModel& Jaw() {
  static const hand::HandModel hand =
      hand::HandModel::Load(std::string(VHGRASP_DATA_DIR) + "/hands/parallel_jaw.json");
  return hand;
}

std::string HandSha() { return io::Sha256OfFile(std::string(VHGRASP_DATA_DIR) + "/hands/parallel_jaw.json"); }

std::vector<DatasetObject> Objects() {
  const fs::path d = fs::path(VHGRASP_DATA_DIR) / "objects";
  return {{{"box_003", d / "box_003.ply", 0.0, std::nullopt}, false},
          {{"bottle_000", d / "bottle_000.ply", 0.0, std::nullopt}, false}};
}

/// Small and quick: 2 scenes per shard, few hypotheses and perturbations, a small image.
Options Quick() {
  Options o;
  o.scenes_per_shard = 2;
  o.touches_min = 0;
  o.touches_max = 1;
  o.code_version = "test";
  eval::Evaluator::Options& e = o.evaluation;
  e.pipeline.hypotheses = 5;
  e.pipeline.use_skeleton_planner = false;
  e.pipeline.surface.max_closings = 100;
  e.pipeline.surface.extra_closings = 0;
  e.truth.perturbations = 4;
  testing::UseQuarterVgaCamera(e.simulator);
  return o;
}

std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Every file of every shard but timings.json, by relative path.
std::map<std::string, std::string> Files(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file() || e.path().filename() == "timings.json") continue;
    out[fs::relative(e.path(), dir).string()] = Read(e.path());
  }
  return out;
}

fs::path TempDir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("vhgrasp_datagen_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

TEST(DatagenEncoding, RoundTripStaysWithinTheFastPathTolerances) {
  constexpr std::size_t kN = 2;
  std::vector<float> views(kN * features::VoxelView::kFloatsPerView);
  Rng rng(3);
  const std::size_t half = views.size() / kN / 2;
  for (std::size_t i = 0; i < kN; ++i) {
    for (std::size_t k = 0; k < half; ++k) {
      views[i * 2 * half + k] = static_cast<float>(rng.Uniform(-1.0, 1.0));
      views[i * 2 * half + half + k] = static_cast<float>(rng.Uniform(0.0, 1.0));
    }
  }
  views[0] = -1.0f;
  views[1] = 1.0f;
  views[half] = 0.0f;
  views[half + 1] = 1.0f;
  std::vector<std::uint8_t> bytes(views.size());
  EncodeViews(views.data(), kN, bytes.data());
  std::vector<float> back(views.size());
  DecodeViews(bytes.data(), kN, back.data());
  double worst_mean = 0, worst_distance_m = 0;
  for (std::size_t i = 0; i < kN; ++i) {
    for (std::size_t k = 0; k < half; ++k) {
      worst_mean = std::max(worst_mean, std::abs(double(back[i * 2 * half + k]) - views[i * 2 * half + k]));
      worst_distance_m = std::max(worst_distance_m, 0.15 * std::abs(double(back[i * 2 * half + half + k]) -
                                                                    views[i * 2 * half + half + k]));
    }
  }
  EXPECT_LE(worst_mean, 1.0 / 255 + 1e-6);
  EXPECT_GT(worst_mean, 1.0 / 600);  // it does quantize
  EXPECT_LE(worst_distance_m, 0.15 / 510 + 1e-7);
  EXPECT_EQ(bytes[0], 0);
  EXPECT_EQ(bytes[1], 255);
  EXPECT_EQ(bytes[half], 0);
  EXPECT_EQ(bytes[half + 1], 255);
  EXPECT_FLOAT_EQ(back[0], -1.0f);
  EXPECT_FLOAT_EQ(back[1], 1.0f);
}

TEST(DatagenScenes, DrawsAreSeededAndCoverTheRanges) {
  Options o = Quick();
  o.touches_max = 5;
  const Generator g(Jaw(), HandSha(), Objects(), o);
  std::set<int> objects, touches;
  for (long long i = 0; i < 200; ++i) {
    const SceneSpec s = g.Scene(i);
    EXPECT_EQ(s.seed, g.Scene(i).seed);
    objects.insert(s.object);
    touches.insert(s.touches);
    EXPECT_GE(s.scale_draw, 0.0);
    EXPECT_LT(s.scale_draw, 1.0);
  }
  EXPECT_EQ(objects, (std::set<int>{0, 1}));
  EXPECT_EQ(touches, (std::set<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_NE(g.Scene(0).seed, g.Scene(1).seed);
  o.seed = 2;
  EXPECT_NE(Generator(Jaw(), HandSha(), Objects(), o).Scene(0).seed, g.Scene(0).seed);
}

TEST(DatagenScenes, ValidationScenesNeverTakeAnEvaluationSeed) {
  Options o = Quick();
  o.part = Part::kValidation;
  const Generator g(Jaw(), HandSha(), Objects(), o);
  std::set<std::uint64_t> eval_seeds;
  for (std::uint64_t s = 1; s <= 10; ++s) {
    eval::Evaluator::Options eo = o.evaluation;
    eo.seed = s;
    const eval::Evaluator e(Jaw(), eo);
    for (const auto& obj : Objects())
      for (int t = 0; t < 1000; ++t) eval_seeds.insert(e.SceneSeed(obj.object.name, t));
  }
  for (long long i = 0; i < 2000; ++i) EXPECT_EQ(eval_seeds.count(g.Scene(i).seed), 0u) << i;
}

TEST(DatagenShards, SameBytesOnOneAndTwoThreadsInAnyOrderAndTheIndexAddsUp) {
  const Generator g(Jaw(), HandSha(), Objects(), Quick());
  const fs::path a = TempDir("a"), b = TempDir("b");
  datagen::Run(g, 0, 2, a, nullptr);
  const IndexReport ia = WriteIndex(a);
  const ThreadPool pool(2);
  g.Prepare(b, 0, 2);
  g.WriteShard(1, b, &pool);
  g.WriteShard(0, b, &pool);
  WriteIndex(b);
  const auto fa = Files(a), fb = Files(b);
  EXPECT_EQ(fa.size(), fb.size());
  for (const auto& [name, bytes] : fa) EXPECT_TRUE(fb.count(name) && fb.at(name) == bytes) << name;
  EXPECT_EQ(ia.shards, 2);
  EXPECT_EQ(ia.scenes, 4);
  EXPECT_TRUE(ia.removed.empty());

  // The arrays hold what shard.json and index.json count; labels are P_G in [0, 1].
  long long samples = 0;
  for (int s = 0; s < 2; ++s) {
    const fs::path d = a / (s == 0 ? "shard-000000" : "shard-000001");
    const nlohmann::json j = nlohmann::json::parse(Read(d / "shard.json"));
    const long long n = j["counts"]["samples"].get<long long>();
    samples += n;
    EXPECT_EQ(Read(d / "views.npy").size(), 128 + 65536 * static_cast<std::size_t>(n));
    const std::string p = Read(d / "p_g.npy");
    ASSERT_EQ(p.size(), 128 + 4 * static_cast<std::size_t>(n));
    for (long long i = 0; i < n; ++i) {
      float v = 0;
      std::memcpy(&v, p.data() + 128 + 4 * i, 4);
      EXPECT_GE(v, 0.0f);
      EXPECT_LE(v, 1.0f);
    }
    std::istringstream meta(Read(d / "meta.jsonl"));
    std::string line;
    long long lines = 0;
    while (std::getline(meta, line)) {
      const nlohmann::json m = nlohmann::json::parse(line);
      EXPECT_EQ(m["hand"], "parallel_jaw");
      EXPECT_TRUE(m["planner"] == "surface" || m["planner"] == "top") << m["planner"];
      ++lines;
    }
    EXPECT_EQ(lines, n);
  }
  EXPECT_EQ(samples, ia.samples);
  EXPECT_GT(samples, 0) << "no candidate in four scenes of a box and a bottle";
  const nlohmann::json index = nlohmann::json::parse(Read(a / "index.json"));
  EXPECT_EQ(index["format"], "vhgrasp.dataset/1");
  EXPECT_EQ(index["totals"]["samples"].get<long long>(), samples);
  long long hist = 0;
  for (const auto& c : index["label_balance"]["histogram_counts"]) hist += c.get<long long>();
  EXPECT_EQ(hist, samples);

  // A damaged shard is found by the index and removed; the rerun remakes it byte for byte.
  {
    std::ofstream cut(b / "shard-000001" / "views.npy", std::ios::binary | std::ios::trunc);
    cut << "cut";
  }
  const IndexReport damaged = WriteIndex(b);
  EXPECT_EQ(damaged.removed, std::vector<long long>{1});
  EXPECT_EQ(damaged.shards, 1);
  const RunReport again = datagen::Run(g, 0, 2, b, &pool);
  EXPECT_EQ(again.shards_skipped, 1);
  WriteIndex(b);
  const auto fc = Files(b);
  for (const auto& [name, bytes] : fa) EXPECT_TRUE(fc.count(name) && fc.at(name) == bytes) << name;
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(DatagenShards, AFolderMadeOtherwiseIsRefusedNamingTheDifference) {
  const fs::path d = TempDir("other");
  Generator(Jaw(), HandSha(), Objects(), Quick()).Prepare(d, 0, 1);
  Options o = Quick();
  o.seed = 7;
  ExpectThrowWith<IoError>([&] { Generator(Jaw(), HandSha(), Objects(), o).Prepare(d, 0, 1); },
                           {"\"seed\" 1 there, 7 here"});
  ExpectThrowWith<IoError>(
      [&] { Generator(Jaw(), std::string(64, '0'), Objects(), Quick()).Prepare(d, 0, 1); }, {"\"hand\""});
  Options p = Quick();
  p.evaluation.truth.perturbations = 5;
  ExpectThrowWith<IoError>([&] { Generator(Jaw(), HandSha(), Objects(), p).Prepare(d, 0, 1); },
                           {"perturbations"});
  fs::remove_all(d);
}

TEST(DatagenSplit, TrainingRefusesValidationObjects) {
  eval::ObjectSplit split;
  split.train = {"box_003"};
  split.validation = {"bottle_000"};
  split.train_seed_first = 1;
  split.train_seed_last = 10;
  split.validation_seed_first = 20;
  split.validation_seed_last = 30;
  ExpectThrowWith<InvalidArgument>([&] { SelectPart(Objects(), split, Part::kTrain); }, {"bottle_000"});
  const auto val = SelectPart(Objects(), split, Part::kValidation);
  ASSERT_EQ(val.size(), 1u);
  EXPECT_EQ(val[0].object.name, "bottle_000");
  std::vector<DatasetObject> mine = {Objects()[0]};
  mine[0].object.name = "my_own_mesh";
  EXPECT_EQ(SelectPart(mine, split, Part::kTrain).size(), 1u);
}

TEST(DatagenOptions, InvalidOptionsAreRefused) {
  Options o = Quick();
  o.touches_min = 3;
  o.touches_max = 2;
  ExpectThrowWith<InvalidArgument>([&] { o.Validate(); }, {"touches"});
  o = Quick();
  o.scenes_per_shard = 0;
  ExpectThrowWith<InvalidArgument>([&] { o.Validate(); }, {"scenes_per_shard"});
  o = Quick();
  o.resized_largest_min_m = 0.3;
  o.resized_largest_max_m = 0.2;
  ExpectThrowWith<InvalidArgument>([&] { o.Validate(); }, {"resized"});
}

}  // namespace
}  // namespace vhgrasp::datagen
