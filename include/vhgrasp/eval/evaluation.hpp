#pragma once
/// \file
/// The paper's evaluation (Ottenhaus et al. 2019, §V, Fig. 5 and Table I) in simulation: per object ×
/// trial × touch count a seeded table scene, the pipeline once (S1–S5), every method ranking the same
/// candidates, and each method's top grasp executed on the true mesh (P_G over perturbed grasps; success iff
/// P_G ≥ 0.8). Results go to a folder as CSV, one row per object × trial × touches × method, appended trial
/// by trial so that a killed run resumes where it stopped.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vhgrasp/core/thread_pool.hpp"
#include "vhgrasp/hand/hand_model.hpp"
#include "vhgrasp/meshing/collision_mesh.hpp"
#include "vhgrasp/pipeline/pipeline.hpp"
#include "vhgrasp/pipeline/simulation.hpp"
#include "vhgrasp/quality/grasp_quality.hpp"
#include "vhgrasp/sim/object_library.hpp"
#include "vhgrasp/sim/scene_simulator.hpp"

namespace vhgrasp::eval {

/// What picks a scene's grasp.
enum class Method {
  kBaseline,  ///< scoring::BaselineScorer: the planner's ε on the estimated mesh (the paper's baseline)
  kNetwork,   ///< the 3D CNN (scoring::NetworkScorer with Options::pipeline.model)
  kOracle,    ///< labels every candidate with the ground truth and picks the best: the ceiling of any scorer
  /// S4 and S5 on the true mesh instead of the estimate (in the true scene frame), its candidates labelled
  /// in order of ε until one reaches the success threshold: what a perfect estimate would give, the ceiling
  /// of the whole perception. Below 100 % where the hand or the planners cannot grasp the object in its
  /// resting pose at all (an 8 cm jaw on a 10 cm can). Its rows carry its own candidate counts. It reads
  /// no touch: an Evaluator keeps a scene's row and gives it to the scene's other touch counts (two of
  /// them running at the same moment each plan it, with the same result).
  kTrueMesh,
};
/// "baseline", "dnn", "oracle", "true_mesh".
std::string_view ToString(Method method);
Method ParseMethod(std::string_view text);

/// An object to evaluate on: a mesh file and the factor from its units to metres (0: as stored, checked by
/// sim::ObjectLibrary).
struct EvalObject {
  std::string name;
  std::filesystem::path file;
  double scale = 0.0;
  /// The seed of the vhgrasp-objects run that made it (a manifest's `seed`); empty for scanned meshes.
  std::optional<std::uint64_t> generator_seed;
};

/// The objects of a source: a folder (every mesh file in it that assimp reads, named by its file stem,
/// sorted) or a manifest (`vhgrasp.objects/1`, as vhgrasp-objects writes it; `file` relative to the
/// manifest, optional per-object `scale`). Throws IoError or FormatError naming the file and the field.
std::vector<EvalObject> ListObjects(const std::filesystem::path& source);

/// The project's object split (`data/splits/objects.json`, `vhgrasp.splits/1`): the shared YCB scans by name
/// and the seed ranges (inclusive) of generated objects for training and for validation.
struct ObjectSplit {
  std::vector<std::string> train;
  std::vector<std::string> validation;
  std::uint64_t train_seed_first = 0, train_seed_last = 0;
  std::uint64_t validation_seed_first = 0, validation_seed_last = 0;
};
/// Throws IoError or FormatError (naming the field) for a file that is not a valid split, and for a split
/// whose parts overlap (a name in both lists, or overlapping seed ranges).
ObjectSplit ReadSplit(const std::filesystem::path& path);

/// The validation part of objects: scanned meshes whose name the split lists as validation, and generated
/// objects whose seed lies in its validation range. Throws InvalidArgument for a generated object from a
/// training seed (training must never be evaluated as validation) or when nothing is left.
std::vector<EvalObject> SelectValidation(const std::vector<EvalObject>& objects, const ObjectSplit& split);

/// One row of trials.csv.
struct TrialRow {
  std::string object;
  int trial = 0;
  int touches = 0;
  std::string method;    ///< the --methods token
  bool success = false;  ///< p_g ≥ the success threshold
  double p_g = 0.0;      ///< of the method's top grasp on the true mesh (0 when the scene failed)
  double score = 0.0;    ///< the method's score of its top grasp (the oracle's: its P_G)
  int hypotheses = 0;    ///< grasps the planners kept (S4)
  int after_s5 = 0;      ///< candidates S5 kept: what every method ranked
  /// Of those, by the planner that made them (skeleton; surface with its top-down hypotheses apart).
  int after_s5_skeleton = 0;
  int after_s5_surface = 0;
  int after_s5_top = 0;
  std::string failure_stage;   ///< empty, or the stage that left no grasp: "S1", "S3", "S4", "S5"
  std::string failure_reason;  ///< one line
  /// Oracle rows: the fraction of candidates with P_G ≥ the threshold; NaN (an empty cell) otherwise.
  double good_fraction = std::numeric_limits<double>::quiet_NaN();
  /// The pipeline's second look (pipeline::Pipeline::Options::retry_below_candidates): empty when none was
  /// taken (and in true_mesh rows), "used" when its candidates are the ones ranked, "first" when the first
  /// look's were kept (the second kept no more), "failed" when it could not be taken.
  std::string second_look;
};

/// Wall time of one trial's stages [ms], for timings.csv (it cannot be bit-identical, so it stays out of
/// trials.csv).
struct TrialTimings {
  std::string object;
  int trial = 0;
  int touches = 0;
  Timings stages;  ///< place, render, S1, S2, S3, S4_mesh, S4_skeleton, S4_surface, S5, and per method
                   ///< "<method>_S6" and "<method>_truth" (P_G labelling)
};

struct TrialResult {
  std::vector<TrialRow> rows;  ///< one per method, in --methods order
  TrialTimings timings;
};

/// A simulated scene's ground truth, in the camera frame C: the true mesh's collision structure, its volume
/// centroid and torque scale, and the true table. Built once per scene for all its labels; Label is const and
/// thread-safe. The scene must outlive it.
class GroundTruth {
 public:
  explicit GroundTruth(const sim::SimulatedScene& scene);
  /// The ground truth of a grasp planned in the frame T_CW (pose_W in W): options with the grasp's preshape
  /// and a seed of its own, Rng(seed, stream). With options.nominal_hull off only P_G is computed.
  quality::GraspQuality Label(const hand::HandModel& hand, quality::GraspEvaluator::Options options,
                              std::uint64_t seed, std::uint64_t stream, const Grasp& grasp,
                              const Eigen::Isometry3d& T_CW, const ThreadPool* pool) const;
  const sim::SimulatedScene& scene() const { return scene_; }

 private:
  const sim::SimulatedScene& scene_;
  const meshing::CollisionMesh mesh_;
  const Eigen::Vector3d centre_;
  const double lambda_;
};

/// The stream of candidate i's P_G seed in a scene (Rng(scene seed, stream)): the oracle's labels and the
/// data generator's are the same numbers.
constexpr std::uint64_t CandidateLabelStream(std::size_t i) { return 1'000'000ULL + i; }

/// One scene through S1–S5, as every evaluation trial and every data-set scene runs it.
struct SceneCandidates {
  /// The rendered scene and its touches (empty when rendering or S1–S3 threw: failure_stage says which; its
  /// estimate has been moved into plan).
  std::optional<pipeline::SimulatedPerception> perceived;
  pipeline::PlanResult plan;              ///< S4–S5: plan.filter.kept are the candidates, in planner order
  int hypotheses = 0;                     ///< grasps the planners kept (S4)
  std::map<std::string, int> by_planner;  ///< candidates after S5 per planner
  /// Empty when some candidate survived; else the stage that left none ("sim", "S1", "S2", "S3", "S4",
  /// "S5") and one line saying why.
  std::string failure_stage, failure_reason;
  /// "": no second look; "used", "first" or "failed" (TrialRow::second_look).
  std::string second_look;
  Timings timings;  ///< place, render, S1, S2, S3, S4_*, S5 [ms]
  const std::vector<Grasp>& candidates() const { return plan.filter.kept; }
};

/// Runs trials. Const and thread-safe; the hand must outlive it.
class Evaluator {
 public:
  struct Options {
    /// Trials per object and touch count, in [1, 100000]; trial t of an object is the same scene for every
    /// touch count (the sweep is paired).
    int trials = 10;
    /// Touch counts, each in [0, 20].
    std::vector<int> touches = {1};
    /// Methods, in the order of the CSV rows; each at most once.
    std::vector<Method> methods = {Method::kBaseline, Method::kOracle};
    /// Seed of everything: scene t of object "name" takes its seed from (seed, name, t).
    std::uint64_t seed = 1;
    /// Success threshold on P_G (the paper's 80 %).
    double success_p_g = 0.8;
    /// The pipeline (exploration.touches is set per touch count; method is the scorer of `baseline`).
    pipeline::Pipeline::Options pipeline;
    sim::SceneSimulator::Options simulator;
    /// The simulated fingertip; no estimate error is measured (error_samples is ignored).
    pipeline::SimulationOptions simulation;
    /// The ground truth: P_G with N = 30 perturbations; its seed is replaced per hypothesis (from the scene's
    /// seed and the candidate's index), its preshape by the grasp's.
    quality::GraspEvaluator::Options truth;
    /// The SHA-256 of the dnn method's model file (pipeline.model), recorded in config.json so that a run
    /// folder is never resumed with another model.
    std::string model_sha256;
    /// The SHA-256 of the hand file (recorded in config.json: a same-named hand with other numbers is another
    /// evaluation); empty when the hand was not read from a file.
    std::string hand_sha256;
    void Validate() const;
  };

  /// Throws InvalidArgument for invalid options and for a method that cannot run (dnn without a model).
  Evaluator(const hand::HandModel& hand, Options options);
  const Options& options() const { return options_; }
  const hand::HandModel& hand() const { return hand_; }

  /// The scene seed of trial `trial` of object `name`.
  std::uint64_t SceneSeed(std::string_view object, int trial) const;

  /// One trial: the scene, S1–S5 once, each method's pick labelled on the true mesh. A scene where S1 finds
  /// nothing, the surface cannot be estimated or no candidate survives is a failure of every method, with
  /// its stage and reason: never an exception (programming errors aside). pool: runs the stages' loops
  /// (none: the calling thread); the result does not depend on it.
  TrialResult RunTrial(const sim::SimObject& object, int trial, int touches,
                       const ThreadPool* pool = nullptr) const;

  /// The scene of `seed` with `touches` touches through S1–S5, as RunTrial runs it: never throws for what a
  /// scene can do wrong (no object found, no surface, no candidate), it says so in failure_stage. simulator:
  /// the scene's options instead of options().simulator (the data generator scales each scene its own way).
  SceneCandidates PlanScene(const sim::SimObject& object, std::uint64_t seed, int touches,
                            const ThreadPool* pool = nullptr,
                            const sim::SceneSimulator::Options* simulator = nullptr) const;

 private:
  const hand::HandModel& hand_;
  Options options_;
  /// true_mesh rows by (object, trial): the same for every touch count (S4 on the truth reads no touch), so
  /// a touch sweep reuses them. Shared by copies; guarded by its own mutex.
  struct TrueMeshCache;
  std::shared_ptr<TrueMeshCache> true_mesh_cache_;
};

/// Progress of a run: trials done (this run and before), their total, trials run by this process, and the
/// seconds it has spent.
struct Progress {
  long long done = 0;
  long long total = 0;
  long long run_here = 0;
  double elapsed_s = 0.0;
};

/// What RunEvaluation did.
struct RunReport {
  long long trials_total = 0;
  long long trials_resumed = 0;  ///< found complete in the folder and skipped
  long long trials_run = 0;
  double wall_s = 0.0;
};

/// Runs every object × trial × touch count not yet in out_dir/trials.csv, one trial per worker of pool at a
/// time (none: one at a time on the calling thread; a lone trial gets the whole pool), appending each
/// finished trial's rows (trials.csv, timings.csv) in one write and fsync, so a killed run loses at most the
/// trials in flight; rows of a trial left incomplete are dropped on resume. When all are done both files are
/// rewritten in a fixed order (objects as given, trial, touches, method): the same seed gives the same
/// trials.csv for any thread count. out_dir/config.json records the options that decide the rows; a folder
/// holding another configuration is refused (IoError naming it). Objects are loaded with `library` on first
/// use. progress is called after every trial, from one thread at a time.
RunReport RunEvaluation(const Evaluator& evaluator, const std::vector<EvalObject>& objects,
                        const sim::ObjectLibrary::Options& library, const std::filesystem::path& out_dir,
                        const ThreadPool* pool, const std::function<void(const Progress&)>& progress = {});

/// Reads a trials.csv (its header as written here). Throws FormatError naming the line and the column.
std::vector<TrialRow> ReadTrials(const std::filesystem::path& path);

/// The Wilson score interval (95 %, z = 1.96) of k successes in n trials: {low, high}; {0, 1} for n = 0.
std::pair<double, double> WilsonInterval(long long k, long long n, double z = 1.959963984540054);

/// summary.md from the rows: per touch count, per object and method the success rate with its Wilson 95 %
/// interval and the mean P_G; the failure ratio of every method to the first; where the scenes failed; the
/// fraction of good candidates; and per method an objects × touches table of success (the paper's Table I).
std::string Summarize(const std::vector<TrialRow>& rows, const std::vector<std::string>& object_order,
                      const std::vector<std::string>& method_order);

}  // namespace vhgrasp::eval
