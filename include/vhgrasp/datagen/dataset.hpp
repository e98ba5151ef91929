#pragma once
/// \file
/// Training data for S6: simulated scenes through S1–S5 exactly as the evaluation runs them
/// (eval::Evaluator::PlanScene), every S5 candidate labelled with the ground truth (eval::GroundTruth: P_G on
/// the true mesh, force closure and ε of the unperturbed grasp) and given the network's inputs
/// (scoring::GraspViews). Written as shards — folders of .npy arrays that numpy reads without this library —
/// each one complete or absent, so a killed run resumes without losing or repeating work. Formats: see
/// docs/datagen.md.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vhgrasp/core/thread_pool.hpp"
#include "vhgrasp/eval/evaluation.hpp"
#include "vhgrasp/hand/hand_model.hpp"

namespace vhgrasp::datagen {

/// Which objects of a split a data set is made of.
enum class Part { kTrain, kValidation };
/// "train" or "validation".
std::string_view ToString(Part part);
/// Throws InvalidArgument for anything else.
Part ParsePart(std::string_view text);

/// An object of a data set: a mesh file with its name and, where known, its factor to metres.
struct DatasetObject {
  eval::EvalObject object;
  /// The mesh is not at its real size (Dex-Net's KIT meshes): every scene scales it by the resize rule of
  /// Options instead of the small jitter of objects stored at real size.
  bool resized = false;
};

/// The objects of `objects` a data set of `part` may use under `split`: for train, objects the split names
/// as validation (or generated from a validation seed) are refused with InvalidArgument naming them; for
/// validation only the split's validation objects are kept (eval::SelectValidation). Objects the split does
/// not mention (a user's own meshes) are taken as given for train.
std::vector<DatasetObject> SelectPart(const std::vector<DatasetObject>& objects,
                                      const eval::ObjectSplit& split, Part part);

struct Options {
  Part part = Part::kTrain;
  /// The base seed: scene i of the data set takes its seed from (seed, i).
  std::uint64_t seed = 1;
  /// Scenes per shard, in [1, 10000]: the unit of work and of resumption.
  int scenes_per_shard = 25;
  /// Touches per scene, uniform in [touches_min, touches_max] (each in [0, 20]).
  int touches_min = 0;
  int touches_max = 5;
  /// Objects at real size: a scene's scale is uniform in [1 − scale_jitter, 1 + scale_jitter], in [0, 0.5].
  double scale_jitter = 0.1;
  /// Resized objects: the largest side uniform in [resized_largest_min_m, resized_largest_max_m] (within
  /// [1 cm, 1 m]), the scale then lowered where needed so that the middle side is at most
  /// resized_middle_max_aperture × the hand's aperture (in (0, 2]; no cap for a hand without aperture_m): an
  /// object lying on its largest face then fits between the fingers across its narrow side.
  double resized_largest_min_m = 0.08;
  double resized_largest_max_m = 0.22;
  double resized_middle_max_aperture = 0.9;
  /// The scenes, the pipeline and the ground truth, as vhgrasp-eval takes them (trials, touches and methods
  /// are not read; the simulator's table scale is replaced per scene).
  eval::Evaluator::Options evaluation;
  /// What built the generator (recorded, and compared on resumption).
  std::string code_version;
  void Validate() const;
};

/// Everything one scene is made from, drawn from (Options::seed, index).
struct SceneSpec {
  long long index = 0;
  std::uint64_t seed = 0;  ///< of the scene (placement, camera, touches, planners, labels)
  int object = 0;          ///< index into the generator's objects
  int touches = 0;         ///< asked for
  double scale_draw = 0;   ///< uniform in [0, 1): the scale within the object's rule
};

/// One shard's outcome.
struct ShardReport {
  long long shard = 0;
  long long scenes = 0;
  long long samples = 0;
  bool skipped = false;  ///< it was complete already
  double wall_s = 0.0;
};

/// Progress of a run: shards and samples done (this run and before), the shards' total, and this run's work.
struct Progress {
  long long shards_done = 0;
  long long shards_total = 0;
  long long samples_done = 0;
  long long scenes_run_here = 0;
  long long samples_run_here = 0;
  double elapsed_s = 0.0;
};

/// Makes the shards of one data set. Const and thread-safe; the hand must outlive it.
class Generator {
 public:
  /// hand_sha256: the hash of the hand file's bytes (a same-named hand with other numbers is another data
  /// set). Object files are hashed here. Throws InvalidArgument for invalid options or no object, IoError
  /// for an object file that cannot be read.
  Generator(const hand::HandModel& hand, std::string hand_sha256, std::vector<DatasetObject> objects,
            Options options);
  ~Generator();
  Generator(const Generator&) = delete;
  Generator& operator=(const Generator&) = delete;

  const Options& options() const { return options_; }
  const std::vector<DatasetObject>& objects() const { return objects_; }
  /// Scene `index` of the data set. Validation scenes never take the seed of a vhgrasp-eval scene of the same
  /// object (trials 0–999 of seeds 1–10): such a seed is drawn again.
  SceneSpec Scene(long long index) const;
  /// The data set's identity, dataset.json: format, part, seeds, rules, code version, hand (name, sha256),
  /// objects (name, sha256, scale, resized), the pipeline's and the ground truth's options.
  std::string IdentityJson() const;
  /// Makes shard `shard` (scenes [shard·K, (shard+1)·K)) in dir/shard-NNNNNN unless it is complete there:
  /// written in a temporary folder beside it and renamed when complete; an incomplete one is replaced. The
  /// scenes run in parallel on pool (none: one after another); the files do not depend on it. dir must hold
  /// this generator's dataset.json (Prepare).
  ShardReport WriteShard(long long shard, const std::filesystem::path& dir, const ThreadPool* pool) const;
  /// Creates dir and its dataset.json, or checks that dir's dataset.json is this generator's: another one is
  /// refused with IoError naming every field that differs. Removes the temporary folders a killed run left of
  /// shards [first, last) (others may belong to a run beside this one: a Slurm array's other tasks).
  void Prepare(const std::filesystem::path& dir, long long first, long long last) const;

  struct Impl;  ///< (the implementation's: caches, hashes)

 private:
  const hand::HandModel& hand_;
  std::string hand_sha256_;
  std::vector<DatasetObject> objects_;
  Options options_;
  std::unique_ptr<Impl> impl_;
};

/// What Run did.
struct RunReport {
  long long shards = 0;
  long long shards_skipped = 0;  ///< complete before
  long long samples_run = 0;
  double wall_s = 0.0;
};

/// Makes shards [first, last) (Generator::Prepare, then WriteShard for each, one after another, its scenes
/// over pool), then the index (WriteIndex). progress is called after every shard.
RunReport Run(const Generator& generator, long long first, long long last, const std::filesystem::path& dir,
              const ThreadPool* pool, const std::function<void(const Progress&)>& progress = {});

/// What the index step found.
struct IndexReport {
  long long shards = 0;            ///< complete and verified
  std::vector<long long> removed;  ///< shards found truncated or corrupt and removed (a rerun redoes them)
  long long samples = 0;
  long long scenes = 0;
};

/// Verifies every shard in dir (its files against the hashes in its shard.json, the arrays' shapes against
/// its counts), removes those that fail, and writes dir/index.json (format vhgrasp.dataset/1: the complete
/// shards with their split, counts and hashes, the totals, the label balance, samples per object) and
/// dir/README.md. Throws IoError when dir holds no dataset.json.
IndexReport WriteIndex(const std::filesystem::path& dir);

/// The views' byte encoding (views.npy): n views of VoxelView::kFloatsPerView floats to as many bytes.
/// Channel 0 (the GPIS mean, clamped to [−1, 1]): q = round((f + 1) · 127.5), decoded f = q / 127.5 − 1,
/// error ≤ 1/255. Channel 1 (distance / clamp, in [0, 1]): q = round(v · 255), decoded v = q / 255, error ≤
/// 1/510 of the clamp (0.3 mm at 0.15 m). Both well inside the fast path's tolerances (0.02 and 1 mm).
void EncodeViews(const float* views, std::size_t n, std::uint8_t* out);
/// The inverse of EncodeViews (up to its rounding).
void DecodeViews(const std::uint8_t* bytes, std::size_t n, float* out);

}  // namespace vhgrasp::datagen
