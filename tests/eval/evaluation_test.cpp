// eval: object sources and the split, one trial (paired methods, the oracle's ceiling, failures counted), and
// a whole run that resumes after being killed to the same CSV, for any thread count.
#include "vhgrasp/eval/evaluation.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "sim_util.hpp"
#include "test_meshes.hpp"
#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/io/mesh_io.hpp"
#include "vhgrasp/sim/object_generator.hpp"

namespace vhgrasp::eval {
namespace {

using testing::ExpectThrowWith;
namespace fs = std::filesystem;

const hand::HandModel& Jaw() {
  static const hand::HandModel hand =
      hand::HandModel::Load(std::string(VHGRASP_DATA_DIR) + "/hands/parallel_jaw.json");
  return hand;
}

/// A quick configuration: few hypotheses and perturbations, a small camera image.
Evaluator::Options Quick() {
  Evaluator::Options o;
  o.trials = 2;
  o.touches = {0};
  o.pipeline.hypotheses = 6;
  o.pipeline.use_skeleton_planner = false;
  o.pipeline.surface.max_closings = 120;
  o.pipeline.surface.extra_closings = 0;
  o.truth.perturbations = 6;
  o.truth.rotation_range_deg = 0.0;
  testing::UseQuarterVgaCamera(o.simulator);
  return o;
}

const sim::SimObject& Cylinder() {
  static const sim::SimObject object = sim::ObjectLibrary().Prepare(
      sim::ObjectGenerator().Generate(1, 1, sim::ObjectKind::kCylinder).mesh, "cylinder");
  return object;
}

TEST(Evaluation, MethodsRankTheSameCandidatesAndTheOracleIsTheCeiling) {
  const Evaluator both(Jaw(), Quick());
  Evaluator::Options only = Quick();
  only.methods = {Method::kBaseline};
  const Evaluator baseline_only(Jaw(), only);
  for (int trial = 0; trial < 2; ++trial) {
    const TrialResult r = both.RunTrial(Cylinder(), trial, 0);
    ASSERT_EQ(r.rows.size(), 2u);
    const TrialRow& b = r.rows[0];
    const TrialRow& o = r.rows[1];
    SCOPED_TRACE("trial " + std::to_string(trial) + ": " + b.failure_stage + " " + b.failure_reason);
    EXPECT_EQ(b.method, "baseline");
    EXPECT_EQ(o.method, "oracle");
    // Paired: one scene, one plan.
    EXPECT_EQ(b.hypotheses, o.hypotheses);
    EXPECT_EQ(b.after_s5, o.after_s5);
    EXPECT_EQ(b.after_s5_skeleton + b.after_s5_surface + b.after_s5_top, b.after_s5);  // every planner named
    EXPECT_EQ(b.after_s5_top, o.after_s5_top);
    EXPECT_EQ(b.failure_stage, o.failure_stage);
    EXPECT_GE(o.p_g, b.p_g);  // the oracle labels every candidate, the baseline's pick among them
    EXPECT_EQ(o.score, o.p_g);
    EXPECT_EQ(b.success, b.p_g >= 0.8);
    EXPECT_EQ(o.success, o.p_g >= 0.8);
    if (o.after_s5 > 0) {
      EXPECT_GE(o.good_fraction, 0.0);
      EXPECT_LE(o.good_fraction, 1.0);
      EXPECT_EQ(o.good_fraction > 0.0, o.success);
      EXPECT_TRUE(std::isnan(b.good_fraction));
    }
    // The candidates do not depend on which methods run: the baseline's row alone is the same.
    const TrialRow alone = baseline_only.RunTrial(Cylinder(), trial, 0).rows.at(0);
    EXPECT_EQ(alone.p_g, b.p_g);
    EXPECT_EQ(alone.score, b.score);
    EXPECT_EQ(alone.after_s5, b.after_s5);
  }
  EXPECT_NE(both.SceneSeed("cylinder", 0), both.SceneSeed("cylinder", 1));
  EXPECT_NE(both.SceneSeed("cylinder", 0), both.SceneSeed("cylindex", 0));
}

TEST(Evaluation, TheRowsSayWhetherTheSecondLookWasTakenAndUsed) {
  // Asked always (more candidates than a plan keeps): the rows that rank the estimate's candidates say what
  // it gave, and they are its when it kept more; true_mesh plans on the truth and says nothing.
  Evaluator::Options o = Quick();
  o.methods = {Method::kBaseline, Method::kTrueMesh};
  o.pipeline.retry_below_candidates = 100000;
  const TrialResult r = Evaluator(Jaw(), o).RunTrial(Cylinder(), 0, 0);
  o.pipeline.retry_below_candidates = 0;
  const TrialResult first = Evaluator(Jaw(), o).RunTrial(Cylinder(), 0, 0);
  o.pipeline.segmenter.free_space_foot_points = o.pipeline.retry_foot_points;
  const TrialResult footed = Evaluator(Jaw(), o).RunTrial(Cylinder(), 0, 0);
  ASSERT_EQ(r.rows.size(), 2u);
  const TrialRow& b = r.rows[0];
  ASSERT_TRUE(b.second_look == "used" || b.second_look == "first") << b.second_look;
  EXPECT_EQ(r.rows[1].second_look, "");
  EXPECT_EQ(first.rows[0].second_look, "");
  const TrialRow& expected = b.second_look == "used" ? footed.rows[0] : first.rows[0];
  EXPECT_EQ(b.second_look == "used", footed.rows[0].after_s5 > first.rows[0].after_s5);
  EXPECT_EQ(b.after_s5, expected.after_s5);
  EXPECT_EQ(b.p_g, expected.p_g);
  EXPECT_EQ(b.score, expected.score);
  EXPECT_TRUE(r.timings.stages.Has("retry"));
  EXPECT_FALSE(first.timings.stages.Has("retry"));
}

TEST(Evaluation, ASceneWhereS1FindsNothingIsAFailureOfEveryMethod) {
  Evaluator::Options o = Quick();
  o.pipeline.segmenter.min_cluster_points = 1000000;  // no cluster this large: S1 finds no object
  const TrialResult r = Evaluator(Jaw(), o).RunTrial(Cylinder(), 0, 1);
  ASSERT_EQ(r.rows.size(), 2u);
  for (const TrialRow& row : r.rows) {
    EXPECT_EQ(row.failure_stage, "S1");
    EXPECT_FALSE(row.success);
    EXPECT_EQ(row.p_g, 0.0);
    EXPECT_EQ(row.touches, 1);
    EXPECT_NE(row.failure_reason.find("S1"), std::string::npos) << row.failure_reason;
    EXPECT_EQ(row.failure_reason.find('\n'), std::string::npos);
  }
}

TEST(Evaluation, TheTrueMeshMethodPlansOnTheTruthWhateverBecameOfTheEstimate) {
  Evaluator::Options o = Quick();
  o.methods = {Method::kBaseline, Method::kTrueMesh};
  const TrialResult r = Evaluator(Jaw(), o).RunTrial(Cylinder(), 0, 0);
  ASSERT_EQ(r.rows.size(), 2u);
  const TrialRow& b = r.rows[0];
  const TrialRow& t = r.rows[1];
  EXPECT_EQ(t.method, "true_mesh");
  EXPECT_EQ(t.object, "cylinder");
  // The jaw spans the upright cylinder: a perfect estimate gives grasps, and one of them holds.
  EXPECT_EQ(t.failure_stage, "") << t.failure_reason;
  EXPECT_GT(t.after_s5, 0);
  EXPECT_EQ(t.after_s5_skeleton + t.after_s5_surface + t.after_s5_top, t.after_s5);
  EXPECT_TRUE(t.success) << t.p_g;
  EXPECT_EQ(t.score, t.p_g);
  EXPECT_TRUE(std::isnan(t.good_fraction));
  EXPECT_TRUE(r.timings.stages.Has("true_mesh_S4"));
  // Another touch count of the same scene: the same row, planned once (no time spent on it again).
  const Evaluator evaluator(Jaw(), o);
  const TrialResult first = evaluator.RunTrial(Cylinder(), 0, 0);
  const TrialResult again = evaluator.RunTrial(Cylinder(), 0, 1);
  EXPECT_EQ(first.rows.at(1).p_g, t.p_g);
  EXPECT_EQ(again.rows.at(1).p_g, t.p_g);
  EXPECT_EQ(again.rows.at(1).after_s5, t.after_s5);
  EXPECT_EQ(again.rows.at(1).touches, 1);
  EXPECT_EQ(again.rows.at(0).touches, 1);
  EXPECT_FALSE(again.timings.stages.Has("true_mesh_S4"));
  // The baseline's row is the same as without it.
  Evaluator::Options only = Quick();
  only.methods = {Method::kBaseline};
  const TrialRow alone = Evaluator(Jaw(), only).RunTrial(Cylinder(), 0, 0).rows.at(0);
  EXPECT_EQ(alone.p_g, b.p_g);
  EXPECT_EQ(alone.after_s5, b.after_s5);
  // S1 finding nothing fails the baseline; the true mesh is planned on as before, in the same scene.
  o.pipeline.segmenter.min_cluster_points = 1000000;
  const TrialResult failed = Evaluator(Jaw(), o).RunTrial(Cylinder(), 0, 0);
  EXPECT_EQ(failed.rows.at(0).failure_stage, "S1");
  EXPECT_EQ(failed.rows.at(1).failure_stage, "");
  EXPECT_EQ(failed.rows.at(1).p_g, t.p_g);
  EXPECT_EQ(failed.rows.at(1).after_s5, t.after_s5);
  // A box no jaw of 8 cm spans lying flat (12 x 12 x 3 cm): the true mesh gives no grasp that holds.
  const sim::SimObject plate =
      sim::ObjectLibrary().Prepare(testing::BoxMesh(Eigen::Vector3d(0.12, 0.12, 0.03)), "plate");
  Evaluator::Options truth_only = Quick();
  truth_only.methods = {Method::kTrueMesh};
  const TrialRow none = Evaluator(Jaw(), truth_only).RunTrial(plate, 0, 0).rows.at(0);
  EXPECT_FALSE(none.success) << none.p_g;
  EXPECT_LT(none.p_g, 0.8);
}

TEST(Evaluation, AKilledRunResumesToTheSameCsvForAnyThreadCount) {
  testing::TempDir dir;
  io::WriteMeshPly(dir / "cylinder.ply", Cylinder().mesh);
  const std::vector<EvalObject> objects = ListObjects(dir.path());
  ASSERT_EQ(objects.size(), 1u);
  EXPECT_EQ(objects[0].name, "cylinder");
  Evaluator::Options o = Quick();
  o.trials = 3;
  o.pipeline.retry_below_candidates = 100000;  // every trial looks again: its column is resumed too
  const Evaluator evaluator(Jaw(), o);
  // Uninterrupted, two trials at a time.
  const ThreadPool pool(2);
  const RunReport whole = RunEvaluation(evaluator, objects, {}, dir / "a", &pool);
  EXPECT_EQ(whole.trials_total, 3);
  EXPECT_EQ(whole.trials_run, 3);
  const std::string expected = testing::ReadText(dir / "a" / "trials.csv");
  const std::vector<TrialRow> rows = ReadTrials(dir / "a" / "trials.csv");
  ASSERT_EQ(rows.size(), 6u);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].trial, static_cast<int>(i / 2));
    EXPECT_EQ(rows[i].method, i % 2 == 0 ? "baseline" : "oracle");
    EXPECT_FALSE(rows[i].second_look.empty());
  }
  {
    std::string bad = expected;
    const std::size_t end = bad.find('\n', bad.find('\n') + 1);  // the first row's end
    const std::size_t comma = bad.rfind(',', end);
    bad.replace(comma + 1, end - comma - 1, "maybe");
    testing::WriteText(dir / "bad.csv", bad);
    ExpectThrowWith<FormatError>([&] { ReadTrials(dir / "bad.csv"); },
                                 {"bad.csv", "line 2, column second_look", "found 'maybe'"});
  }
  {
    // A resumed row is checked as strictly as new input: a P_G of 7 is refused, not summarized as 4.00.
    std::string bad = expected;
    const std::size_t start = bad.find('\n') + 1;  // the first row
    std::size_t comma = start;
    for (int k = 0; k < 5; ++k) comma = bad.find(',', comma) + 1;  // the start of p_g
    bad.replace(comma, bad.find(',', comma) - comma, "7");
    testing::WriteText(dir / "p_g.csv", bad);
    ExpectThrowWith<FormatError>([&] { ReadTrials(dir / "p_g.csv"); },
                                 {"p_g.csv", "line 2, column p_g", "[0, 1], found 7"});
  }
  EXPECT_NE(testing::ReadText(dir / "a" / "summary.md").find("| **all** |"), std::string::npos);
  EXPECT_NE(testing::ReadText(dir / "a" / "timings.csv").find("oracle_truth"), std::string::npos);

  // Killed after its first trial (the progress callback stands in for kill -9), with half a row written
  // after it, as a write cut short leaves it; then resumed on one thread.
  struct Killed {};
  EXPECT_THROW(RunEvaluation(evaluator, objects, {}, dir / "b", nullptr,
                             [](const Progress& p) {
                               if (p.run_here == 1) throw Killed{};
                             }),
               Killed);
  {
    std::ofstream cut(dir / "b" / "trials.csv", std::ios::app);
    cut << "cylinder,1,0,baseline,0,0.5";
  }
  const RunReport resumed = RunEvaluation(evaluator, objects, {}, dir / "b", nullptr);
  EXPECT_EQ(resumed.trials_resumed, 1);
  EXPECT_EQ(resumed.trials_run, 2);
  EXPECT_EQ(testing::ReadText(dir / "b" / "trials.csv"), expected);
  // A finished folder reruns nothing; more trials extend it.
  EXPECT_EQ(RunEvaluation(evaluator, objects, {}, dir / "b", nullptr).trials_run, 0);
  // A folder made with other options is refused, not mixed.
  Evaluator::Options other = o;
  other.seed = 2;
  ExpectThrowWith<IoError>([&] { RunEvaluation(Evaluator(Jaw(), other), objects, {}, dir / "b", nullptr); },
                           {"other options", "another --out"});
  // And one made with the one-view estimate's symmetry completion on, resumed with it off.
  other = o;
  other.pipeline.segmenter.symmetry = !o.pipeline.segmenter.symmetry;
  ExpectThrowWith<IoError>([&] { RunEvaluation(Evaluator(Jaw(), other), objects, {}, dir / "b", nullptr); },
                           {"other options", "\"symmetry\""});
  // So is the same hand with another closing model (a compliant wrist).
  std::string text = testing::ReadText(std::string(VHGRASP_DATA_DIR) + "/hands/parallel_jaw.json");
  text.insert(text.find('{') + 1, R"("wrist_lift_m": 0.02, )");
  const hand::HandModel lifting = hand::HandModel::Parse(text, "parallel_jaw.json");
  ASSERT_EQ(lifting.name(), Jaw().name());
  ExpectThrowWith<IoError>([&] { RunEvaluation(Evaluator(lifting, o), objects, {}, dir / "b", nullptr); },
                           {"other options", "wrist_lift_m"});
}

TEST(Evaluation, WilsonIntervalsAndTheSummaryTables) {
  // Known values: 8 of 10 → [0.490, 0.943]; 0 of 10 → [0, 0.278]; 10 of 10 → [0.722, 1].
  auto [lo, hi] = WilsonInterval(8, 10);
  EXPECT_NEAR(lo, 0.4902, 1e-3);
  EXPECT_NEAR(hi, 0.9433, 1e-3);
  std::tie(lo, hi) = WilsonInterval(0, 10);
  EXPECT_NEAR(lo, 0.0, 1e-12);
  EXPECT_NEAR(hi, 0.2775, 1e-3);
  std::tie(lo, hi) = WilsonInterval(10, 10);
  EXPECT_NEAR(lo, 0.7225, 1e-3);
  EXPECT_NEAR(hi, 1.0, 1e-12);
  std::vector<TrialRow> rows;
  for (int t = 0; t < 4; ++t) {
    for (const char* m : {"baseline", "oracle"}) {
      TrialRow r;
      r.object = "mug";
      r.trial = t;
      r.touches = t % 2;
      r.method = m;
      r.success = std::string(m) == "oracle" || t == 0;
      r.p_g = r.success ? 0.9 : 0.1;
      r.after_s5_surface = t == 3 ? 0 : 10 + t;  // trials 0-2: 10, 11, 12 surface candidates
      r.after_s5_top = t;                        // 0, 1, 2, 3
      r.after_s5 = r.after_s5_surface + r.after_s5_top;
      rows.push_back(r);
    }
  }
  rows[3].failure_stage = "S5";  // trial 1, oracle
  const std::string s = Summarize(rows, {"mug"}, {"baseline", "oracle"});
  EXPECT_NE(s.find("## 0 touches"), std::string::npos) << s;
  EXPECT_NE(s.find("## 1 touch\n"), std::string::npos) << s;
  // 0 touches: trials 0 and 2; baseline 1/2, oracle 2/2.
  EXPECT_NE(s.find("| mug | 50 % (1/2,"), std::string::npos) << s;
  EXPECT_NE(s.find("Failures, baseline : oracle = 1 : 0."), std::string::npos) << s;
  EXPECT_NE(s.find("| oracle | S5 | 1 |"), std::string::npos) << s;
  EXPECT_NE(s.find("success % by touches"), std::string::npos) << s;
  // Candidates (the first method's rows): after S5 10, 12, 14, 3; planners counted per scene.
  EXPECT_NE(s.find("4 of 4 scenes have at least one candidate, 0 at least 20."), std::string::npos) << s;
  EXPECT_NE(s.find("| surface | 3 | 33 |"), std::string::npos) << s;
  EXPECT_NE(s.find("| top | 3 | 6 |"), std::string::npos) << s;
  EXPECT_NE(s.find("| skeleton | 0 | 0 |"), std::string::npos) << s;
  EXPECT_EQ(s.find("perfect estimate"), std::string::npos) << s;
  EXPECT_EQ(s.find("second look"), std::string::npos) << s;  // none taken: not mentioned
  // Second looks in trials 2 (used) and 3 (the first look's kept), counted once per scene.
  std::vector<TrialRow> looked = rows;
  for (TrialRow& r : looked) r.second_look = r.trial == 2 ? "used" : r.trial == 3 ? "first" : "";
  const std::string l = Summarize(looked, {"mug"}, {"baseline", "oracle"});
  EXPECT_NE(l.find("taken in 2 of 4 scenes; its candidates were used in 1."), std::string::npos) << l;
  // With true_mesh rows (their own 50 candidates each), first in the order: the scene counts still come
  // from the estimate's; over the scenes the true mesh grasps (all but trial 2) each method's success.
  std::vector<TrialRow> with = rows;
  for (int t = 0; t < 4; ++t) {
    TrialRow r;
    r.object = "mug";
    r.trial = t;
    r.touches = t % 2;
    r.method = "true_mesh";
    r.success = t != 2;
    r.p_g = r.success ? 0.95 : 0.5;
    r.after_s5 = r.after_s5_surface = 50;
    with.push_back(r);
  }
  const std::string w = Summarize(with, {"mug"}, {"true_mesh", "baseline", "oracle"});
  EXPECT_NE(w.find("4 of 4 scenes have at least one candidate, 0 at least 20."), std::string::npos) << w;
  // 0 touches: trials 0 and 2, only 0 grasped (10 candidates); 1 touch: trials 1 and 3 (12 and 3).
  EXPECT_NE(w.find("| 0 | 1 of 2 | 100 % (1/1, 21–100) | 100 % (1/1, 21–100) | 1 / 0 |"), std::string::npos)
      << w;
  EXPECT_NE(w.find("| 1 | 2 of 2 | 0 % (0/2, 0–66) | 100 % (2/2, 34–100) | 2 / 0 |"), std::string::npos) << w;
  // true_mesh alone: its own table, nothing over the scenes it grasps, no estimate's candidates to count.
  const std::string alone = Summarize(with, {"mug"}, {"true_mesh"});
  EXPECT_NE(alone.find("| mug | 50 % (1/2,"), std::string::npos) << alone;
  EXPECT_NE(alone.find("| mug | 100 % (2/2,"), std::string::npos) << alone;
  EXPECT_EQ(alone.find("perfect estimate"), std::string::npos) << alone;
  EXPECT_EQ(alone.find("scenes have at least one candidate"), std::string::npos) << alone;
}

TEST(Evaluation, ObjectSourcesAndTheSplitAreCheckedAndNamed) {
  testing::TempDir dir;
  testing::WriteText(
      dir / "manifest.json",
      R"({"format": "vhgrasp.objects/1", "seed": 7, "objects": [{"name": "a", "file": "a.ply"},)"
      R"( {"name": "b", "file": "b.ply", "scale": 0.001}]})");
  const std::vector<EvalObject> m = ListObjects(dir / "manifest.json");
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[1].scale, 0.001);
  EXPECT_EQ(m[0].file, dir / "a.ply");
  EXPECT_EQ(*m[0].generator_seed, 7u);
  testing::WriteText(dir / "bad.json",
                     R"({"format": "vhgrasp.objects/1", "objects": [{"file": "a.ply", "scale": -1}]})");
  ExpectThrowWith<FormatError>([&] { ListObjects(dir / "bad.json"); }, {"bad.json", "objects[0].scale"});
  ExpectThrowWith<IoError>([&] { ListObjects(dir / "none"); }, {"does not exist"});
  testing::WriteText(dir / "split.json",
                     R"({"format": "vhgrasp.splits/1", "train": ["x"], "validation": ["y"],)"
                     R"( "generated": {"train_seeds": [1, 5], "validation_seeds": [6, 9]}})");
  const ObjectSplit split = ReadSplit(dir / "split.json");
  std::vector<EvalObject> objects = {
      {"x", "x.obj", 0.0, std::nullopt}, {"y", "y.obj", 0.0, std::nullopt}, {"g", "g.ply", 0.0, 7}};
  const std::vector<EvalObject> v = SelectValidation(objects, split);
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].name, "y");
  EXPECT_EQ(v[1].name, "g");
  objects.push_back({"t", "t.ply", 0.0, 3});
  ExpectThrowWith<InvalidArgument>([&] { SelectValidation(objects, split); }, {"'t'", "training seed"});
  testing::WriteText(dir / "overlap.json",
                     R"({"format": "vhgrasp.splits/1", "train": ["x"], "validation": ["x"],)"
                     R"( "generated": {"train_seeds": [1, 5], "validation_seeds": [6, 9]}})");
  ExpectThrowWith<FormatError>([&] { ReadSplit(dir / "overlap.json"); }, {"'x' is in train too"});
  // The project's own split file is valid and keeps training and validation apart.
  const ObjectSplit project = ReadSplit(fs::path(VHGRASP_DATA_DIR) / "splits" / "objects.json");
  EXPECT_GE(project.validation.size(), 8u);
  EXPECT_GE(project.train.size(), 12u);
}

}  // namespace
}  // namespace vhgrasp::eval
