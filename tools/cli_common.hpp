#pragma once
// Shared plumbing of the vhgrasp-* tools: exit codes (design §7), error reporting, JSON of Eigen values.

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <algorithm>
#include <charconv>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <functional>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "vhgrasp/core/data_files.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/thread_pool.hpp"
#include "vhgrasp/core/timer.hpp"
#include "vhgrasp/io/cloud_io.hpp"
#include "vhgrasp/perception/segmenter.hpp"
#include "vhgrasp/pipeline/pipeline.hpp"
#include "vhgrasp/scoring/grasp_network.hpp"

namespace vhgrasp::cli {

/// Exit codes of every tool (design §7).
enum ExitCode : int {
  kSuccess = 0,
  kUsage = 1,      ///< bad command line or option value
  kBadInput = 2,   ///< unreadable or invalid input file
  kNoObject = 3,   ///< no object found
  kNoGrasp = 4,    ///< no feasible grasp
  kInternal = 70,  ///< a bug: please report it with the command line
};

/// Parses the command line; returns an exit code when the tool should stop (help printed or a usage error).
inline std::optional<int> Parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
    return std::nullopt;
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kSuccess : kUsage;
  }
}

/// Runs body, mapping vhgrasp's errors to exit codes with the message on stderr.
/// not_found_code is the code for NotFoundError (kNoObject or kNoGrasp, depending on the tool's stage).
inline int Guard(const char* tool, int not_found_code, const std::function<int()>& body) {
  try {
    return body();
  } catch (const InvalidArgument& e) {
    std::cerr << tool << ": " << e.what() << "\n";
    return kUsage;
  } catch (const NotFoundError& e) {
    std::cerr << tool << ": " << e.what() << "\n";
    return not_found_code;
  } catch (const Error& e) {  // IoError, FormatError, ModelError
    std::cerr << tool << ": " << e.what() << "\n";
    return kBadInput;
  } catch (const std::exception& e) {
    std::cerr << tool << ": internal error: " << e.what() << "\n";
    return kInternal;
  }
}

/// io::ReadCloud, with its warnings (data the header does not declare, …) printed to stderr as "TOOL:
/// warning:".
inline io::CloudReadResult ReadCloud(const char* tool, const std::filesystem::path& path) {
  io::CloudReadResult r = io::ReadCloud(path);
  for (const std::string& w : r.warnings) std::cerr << tool << ": warning: " << w << "\n";
  return r;
}

/// A file shipped in data/ (hands, scenes): next to an installed tool (PREFIX/share/vhgrasp/...), else in the
/// source tree the tool was built from. Returns the path, or throws IoError listing where it looked.
inline std::filesystem::path FindDataFile(const std::filesystem::path& relative) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  std::vector<fs::path> candidates;
  if (!ec) candidates.push_back(exe.parent_path().parent_path() / "share" / "vhgrasp" / relative);
  candidates.push_back(fs::path(VHGRASP_SOURCE_DATA_DIR) / relative);
  std::string tried;
  for (const auto& c : candidates) {
    if (fs::exists(c, ec)) return c;
    tried += (tried.empty() ? "" : ", ") + c.string();
  }
  throw IoError(relative, "not found (looked in " + tried + ")");
}

/// --hand's help: the shipped hands' names (data/hands/*.json, as FindDataFile finds them) and that a hand
/// file's path is taken too.
inline std::string HandOptionHelp() {
  const std::vector<std::string> names = ShippedHandNames();
  if (names.empty()) return "a hand file (no shipped hands found)";
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  return "a shipped hand (" + list + ") or a hand file";
}

/// A hand given as a shipped name (data/hands/NAME.json) or a path to a hand file.
inline std::filesystem::path HandFile(const std::string& name_or_path) {
  return vhgrasp::HandFile(name_or_path);
}

/// S4 and S5's options, one set for every tool that plans (vhgrasp-plan, -eval, -datagen). Returns what to
/// call after parsing (the planners list and the on/off switches).
inline std::function<void()> AddPlannerOptions(CLI::App& app, pipeline::Pipeline::Options& o) {
  auto planners = std::make_shared<std::string>("skeleton,surface");
  auto adaptive_top = std::make_shared<std::string>(o.surface.adaptive_top_fraction ? "on" : "off");
  app.add_option("--planners", *planners, "S4 planners, comma-separated: skeleton, surface")
      ->capture_default_str();
  app.add_option("--hypotheses", o.hypotheses, "grasps wanted from each planner")->capture_default_str();
  app.add_option("--max_attempts", o.surface.max_attempts,
                 "surface planner: hypotheses drawn at most (those dropped before closing included)")
      ->capture_default_str();
  app.add_option("--max_closings", o.surface.max_closings,
                 "surface planner: hypotheses closed at most (the cost of planning), unless fewer than "
                 "--enough_grasps are kept by then")
      ->capture_default_str();
  app.add_option("--extra_closings", o.surface.extra_closings,
                 "surface planner: closings beyond --max_closings while fewer than --enough_grasps are kept "
                 "(a thin or low object) and the hand's aperture spans the estimate's footprint; 0: none")
      ->capture_default_str();
  app.add_option("--enough_grasps", o.surface.enough_grasps,
                 "surface planner: grasps that make --extra_closings unneeded")
      ->capture_default_str();
  app.add_option("--refine_fraction", o.surface.refine_fraction,
                 "surface planner: share of hypotheses that refine a kept grasp (moved up to 1 cm, turned "
                 "up to 8 deg) where fresh ones are kept at under 10 % per closing; 0: none")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--roll_samples", o.surface.roll_samples,
                 "surface planner: rolls per surface point, each with the next preshape")
      ->capture_default_str();
  app.add_option("--top_fraction", o.surface.top_fraction,
                 "surface planner: share of its hypotheses made top-down at the footprint's midline (planner "
                 "'top'); 0: none")
      ->capture_default_str();
  app.add_option(
         "--adaptive_top_fraction", *adaptive_top,
         "surface planner: start at --top_fraction and shift the share between top and side hypotheses "
         "toward the kind whose closings are kept more often (within 0.1-0.9): on or off")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  app.add_option(
         "--top_tilt_max_deg", o.surface.top_tilt_max_deg,
         "surface planner: top hypotheses tilt about the hand's curling axis by a random signed angle "
         "up to this [deg]")
      ->capture_default_str();
  app.add_option("--preshapes", o.surface.preshapes,
                 "surface planner: preshapes tried (names in the hand file); default: every preshape")
      ->delimiter(',');
  app.add_option("--min_quality", o.trial.min_quality, "smallest epsilon kept (both planners)")
      ->capture_default_str();
  app.add_option("--retreat_m", o.trial.execution.retreat_m,
                 "back-off from the first touch before closing [m]")
      ->capture_default_str();
  app.add_option("--interval_m", o.skeleton.interval_m, "skeleton planner: spacing of grasp points [m]")
      ->capture_default_str();
  app.add_option("--planning_max_faces", o.planning_max_faces, "faces of the decimated mesh the planners use")
      ->capture_default_str();
  app.add_option("--resolution_m", o.meshing.resolution_m, "marching-cubes grid spacing [m]")
      ->capture_default_str();
  app.add_option("--reach_cone_deg", o.filter.reach_cone_deg,
                 "S5: approach within this angle of the reach axis (W: forward and 45 deg down); 180: off")
      ->capture_default_str();
  app.add_option("--max_approach_elevation_deg", o.filter.max_approach_elevation_deg,
                 "S5: steepest upward approach [deg]")
      ->capture_default_str();
  app.add_option("--table_clearance_m", o.filter.table_clearance_m,
                 "S5: the hand stays this high above the table [m]")
      ->capture_default_str();
  return [&o, planners, adaptive_top] {
    o.surface.adaptive_top_fraction = *adaptive_top == "on";
    o.use_skeleton_planner = planners->find("skeleton") != std::string::npos;
    o.use_surface_planner = planners->find("surface") != std::string::npos;
    for (std::string_view rest = *planners; !rest.empty();) {
      const auto comma = rest.find(',');
      const std::string_view name = rest.substr(0, comma);
      if (name != "skeleton" && name != "surface") {
        throw vhgrasp::InvalidArgument("--planners: unknown planner '" + std::string(name) +
                                       "'; expected skeleton and/or surface");
      }
      rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
    }
  };
}

/// The shipped S6 model of a hand: models/HAND.vgnn next to an installed tool (PREFIX/share/vhgrasp/models),
/// else in the source tree the tool was built from; nullopt when there is none.
inline std::optional<std::filesystem::path> ShippedModel(const std::string& hand) {
  return ShippedModelFile(hand);
}

/// Loads S6's model for hand (read from hand_file): a grasp network (scoring::CheckGraspNetwork) made for
/// this hand. A model of another hand is refused (InvalidArgument naming both); one whose hand file hash
/// differs from hand_file's is warned of on stderr.
inline std::shared_ptr<const nn::Network> LoadModel(const char* tool, const std::filesystem::path& path,
                                                    const hand::HandModel& hand,
                                                    const std::string& hand_sha256) {
  auto net = std::make_shared<const nn::Network>(nn::Network::Load(path));
  scoring::CheckGraspNetwork(*net, path.string());
  if (!net->hand().empty() && net->hand() != hand.name()) {
    throw InvalidArgument(path.string() + ": the model was trained for the hand '" + net->hand() +
                          "', not for '" + hand.name() + "'; give --hand " + net->hand() +
                          " or a model made for " + hand.name());
  }
  if (!net->hand_sha256().empty() && net->hand_sha256() != hand_sha256) {
    std::cerr << tool << ": warning: " << path.string() << " was trained with another '" << hand.name()
              << "' hand file (sha256 " << net->hand_sha256().substr(0, 12) << "..., this one "
              << hand_sha256.substr(0, 12) << "...): its scores may not fit this hand\n";
  }
  return net;
}

/// Refuses (InvalidArgument: exit 1) an output that is one of the inputs, the same file by
/// std::filesystem::equivalent (through links and other spellings too): a run would replace what it reads.
/// outputs: {option, path}; empty paths are skipped.
inline void RefuseOutputsOverInputs(const std::vector<std::pair<std::string, std::string>>& outputs,
                                    const std::vector<std::string>& inputs) {
  namespace fs = std::filesystem;
  for (const auto& [option, out] : outputs) {
    if (out.empty()) continue;
    for (const std::string& in : inputs) {
      std::error_code ec;
      if (!in.empty() && fs::equivalent(out, in, ec) && !ec)
        throw InvalidArgument(option + " " + out + " is the input " + in +
                              ": writing it would replace what is read; give another file");
    }
  }
}

/// --threads: the workers of the run's one ThreadPool (MakePool); `what` says what they run.
inline CLI::Option* AddThreadsOption(CLI::App& app, int& threads, const std::string& what) {
  return app
      .add_option("--threads", threads,
                  what + " (0: every CPU this process may use); results do not depend on it")
      ->capture_default_str();
}

/// The run's worker pool for --threads; InvalidArgument naming the flag for a count outside [0, 1024].
inline std::unique_ptr<ThreadPool> MakePool(int threads) {
  if (threads < 0 || threads > 1024) {
    throw InvalidArgument("--threads = " + std::to_string(threads) +
                          "; must be in [0, 1024] (0: every CPU this process may use)");
  }
  return std::make_unique<ThreadPool>(threads);
}

inline nlohmann::ordered_json ToJson(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

/// A transform as a nested 4×4 array of rows (design §2).
inline nlohmann::ordered_json ToJson(const Eigen::Isometry3d& T) {
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  const Eigen::Matrix4d m = T.matrix();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

inline nlohmann::ordered_json ToJson(const Timings& timings) {
  nlohmann::ordered_json out = nlohmann::ordered_json::object();
  for (const auto& [name, ms] : timings.entries()) out[name] = ms;
  return out;
}

/// "timings (ms) S1 12.3, S2 …": the one line every tool's table ends with.
inline std::string TimingsLine(const Timings& timings) { return "timings (ms) " + timings.Report(); }

/// For unsigned options (seeds, counts): CLI11 reads "-1" into an unsigned integer as 2^64 − 1; this refuses
/// a sign.
inline const CLI::Validator kNoSign(
    [](std::string& text) {
      std::uint64_t v = 0;
      const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
      return !text.empty() && ec == std::errc() && end == text.data() + text.size()
                 ? std::string()
                 : "must be an integer in [0, 18446744073709551615], found '" + text + "'";
    },
    "UINT");

/// Adds "--NAME x y z" filling an optional vector.
inline CLI::Option* AddVector3(CLI::App& app, const std::string& name, std::optional<Eigen::Vector3d>& target,
                               const std::string& help) {
  return app
      .add_option_function<std::vector<double>>(
          name, [&target](const std::vector<double>& v) { target = Eigen::Vector3d(v[0], v[1], v[2]); }, help)
      ->expected(3)
      ->type_name("X Y Z");
}

/// The one-view estimate's options: "--free_space on|off", the GPIS's free-space observations (S1 samples
/// them; Segmenter::Options::free_space_points), and "--symmetry on|off", S1's symmetry completion
/// (Segmenter::Options::symmetry); both on by default, both off: the paper's one-view estimate. Call the
/// returned function after parsing.
inline std::function<void()> AddOneViewOptions(CLI::App& app, perception::Segmenter::Options& o) {
  auto text = std::make_shared<std::string>(o.free_space_points > 0 ? "on" : "off");
  app.add_option(
         "--free_space", *text,
         "S1/S3: bound the estimate by the free space the camera saw (rays to the table and the object, "
         "the table around it, under the table): on, or off")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  auto symmetry = std::make_shared<std::string>(o.symmetry ? "on" : "off");
  app.add_option("--symmetry", *symmetry,
                 "S1/S3: guess the hidden side by mirroring the seen one about the vertical planes the free "
                 "space allows (S1's report names them): on, or off. Both off: the paper's one-view estimate")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  const int points = o.free_space_points > 0 ? o.free_space_points : 150;
  return [text, symmetry, &o, points] {
    o.free_space_points = *text == "on" ? points : 0;
    o.symmetry = *symmetry == "on";
  };
}

/// The free space's finer options, for measurements (tools/eval/free_space_error.py, vhgrasp-eval ablations):
/// "--free_space_foot_points" (S1: Segmenter::Options::free_space_foot_points), "--free_space_rows" and
/// "--free_space_margin_m" (S3: gpis::Gpis::Options). Validated where they are used.
inline void AddFreeSpaceTuningOptions(CLI::App& app, perception::Segmenter::Options& s,
                                      gpis::Gpis::Options& g) {
  app.add_option(
         "--free_space_foot_points", s.free_space_foot_points,
         "S1: most extra free-space candidates 3-9 mm above the seen table beside the object (0: none, "
         "the default)")
      ->capture_default_str();
  app.add_option("--free_space_rows", g.free_space_rows,
                 "S3: most free-space rows a fit adds (those the first fit contradicts)")
      ->capture_default_str();
  app.add_option("--free_space_margin_m", g.free_space_margin_m,
                 "S3: a free-space row says the surface is this far away, or as far as the observed object "
                 "or its shadow where that is nearer [m]")
      ->capture_default_str();
}

/// The second look (Pipeline::Options::retry_below_candidates, retry_foot_points): "--retry_below_candidates"
/// and "--retry_foot_points", in every tool that runs S4-S5 on a cloud. Validated by the Pipeline.
inline void AddSecondLookOptions(CLI::App& app, pipeline::Pipeline::Options& o) {
  app.add_option("--retry_below_candidates", o.retry_below_candidates,
                 "S4-S5: when S5 keeps fewer candidates than this, look again: S1 with free space at the "
                 "object's foot, S3 refitted on the same touches (no new touch), S4-S5 on that estimate; "
                 "the plan with more candidates is kept (0: never)")
      ->capture_default_str();
  app.add_option("--retry_foot_points", o.retry_foot_points,
                 "S1 of the second look: most free-space candidates 3-9 mm above the seen table beside the "
                 "object (as --free_space_foot_points)")
      ->capture_default_str();
}

/// "--segmentation euclidean|lccp" (Segmenter::Options::segmentation): the one text every tool that runs S1
/// shows. Call the returned function after parsing; it throws InvalidArgument for an unknown name.
inline std::function<void()> AddSegmentationOption(CLI::App& app, perception::Segmenter::Options& o) {
  auto text = std::make_shared<std::string>(perception::ToString(o.segmentation));
  app.add_option(
         "--segmentation", *text,
         "S1: how the points above the table are split into objects: euclidean (connected components) "
         "or lccp (supervoxels + locally convex connected patches: touching objects come apart)")
      ->capture_default_str();
  return [text, &o] { o.segmentation = perception::ParseSegmentation(*text); };
}

/// The S1 options of every tool that runs the segmenter (vhgrasp-segment, vhgrasp-plan): one list, registered
/// on the app in the constructor; Apply() after parsing converts the text- and list-valued ones. Must outlive
/// the parse.
class SegmenterOptions {
 public:
  SegmenterOptions(CLI::App& app, perception::Segmenter::Options& o)
      : o_(o),
        choice_(perception::ToString(o.cluster_choice)),
        merge_occluded_(o.merge_occluded ? "on" : "off"),
        merge_hanging_(o.merge_hanging ? "on" : "off"),
        merge_overhang_(o.merge_overhang ? "on" : "off") {
    app.add_option(
        "--cluster,--cluster_index", o.cluster_index,
        "S1: take this cluster (0-based, as vhgrasp-segment lists them, largest first) instead of the "
        "default choice");
    app.add_option("--cluster_choice", choice_,
                   "S1: default choice of the object: largest, or nearest (to "
                   "--nearest_to_C)")
        ->capture_default_str();
    AddVector3(app, "--nearest_to_C", nearest_, "S1: point in C [m] for --cluster_choice nearest");
    AddVector3(app, "--up_C", o.up_C,
               "S1: up direction in C (default: 0 -1 0, up for a head camera's optical frame)");
    app.add_option("--crop_box_C", crop_,
                   "S1: crop box in C before anything else [m]: xmin ymin zmin xmax ymax zmax")
        ->expected(6);
    apply_segmentation_ = AddSegmentationOption(app, o);
    app.add_option("--max_range_m", o.max_range_m, "S1: drop points farther from the sensor [m]")
        ->capture_default_str();
    app.add_option("--voxel_leaf_m", o.voxel_leaf_m, "S1: voxel size for planes and clustering [m]")
        ->capture_default_str();
    app.add_option("--plane_distance_m", o.plane_distance_m, "S1: RANSAC plane inlier distance [m]")
        ->capture_default_str();
    app.add_option("--plane_max_iterations", o.plane_max_iterations, "S1: RANSAC iterations per plane")
        ->capture_default_str();
    app.add_option("--max_planes", o.max_planes, "S1: planes extracted before choosing the table")
        ->capture_default_str();
    app.add_option("--min_plane_fraction", o.min_plane_fraction,
                   "S1: smallest plane, as a fraction of the points")
        ->capture_default_str();
    app.add_option("--max_tilt_deg", o.max_tilt_deg, "S1: largest table tilt from up [deg]")
        ->capture_default_str();
    app.add_option(
           "--parallel_tolerance_deg", o.parallel_tolerance_deg,
           "S1: planes this close in tilt are parallel; the support nearest the sensor is the table [deg]")
        ->capture_default_str();
    app.add_option(
           "--support_fraction", o.support_fraction,
           "S1: a plane less than --max_height_m above a lower one, over its footprint, is the top of an "
           "object on it (not the table) when it and what stands on it are fewer than this fraction of "
           "the points above the lower plane")
        ->capture_default_str();
    app.add_option("--max_height_m", o.max_height_m, "S1: highest object point above the table [m]")
        ->capture_default_str();
    app.add_option("--cluster_tolerance_m", o.cluster_tolerance_m, "S1: Euclidean clustering distance [m]")
        ->capture_default_str();
    app.add_option("--min_cluster_points", o.min_cluster_points,
                   "S1: smallest cluster, in downsampled points")
        ->capture_default_str();
    app.add_option("--lccp_seed_resolution_m", o.lccp_seed_resolution_m,
                   "S1, lccp: supervoxel seed spacing [m]")
        ->capture_default_str();
    app.add_option("--lccp_concavity_tolerance_deg", o.lccp_concavity_tolerance_deg,
                   "S1, lccp: junctions concave by less than this still join patches [deg]")
        ->capture_default_str();
    app.add_option(
           "--merge_occluded", merge_occluded_,
           "S1: join clusters that are parts of one object seen on either side of a nearer one (both on "
           "the table, tops at one height, the gap between them hidden by a third cluster): on or off")
        ->capture_default_str()
        ->check(CLI::IsMember({"on", "off"}));
    app.add_option(
           "--merge_hanging", merge_hanging_,
           "S1, lccp: join a patch that hangs from the patches it touches (its lowest point above the "
           "table, little of its bottom on a patch below: a part cut off at a concave junction, as a "
           "drill's grip), not a box stacked on another: on or off")
        ->capture_default_str()
        ->check(CLI::IsMember({"on", "off"}));
    app.add_option(
           "--merge_overhang", merge_overhang_,
           "S1: join a patch resting on the table to the patch its overhanging part goes on behind (a part "
           "in the air above seen table, within --overhang_max_gap_m of the other, the gap hidden by it: a "
           "standing drill's grip behind its barrel): on or off")
        ->capture_default_str()
        ->check(CLI::IsMember({"on", "off"}));
    app.add_option(
           "--overhang_max_gap_m", o.overhang_max_gap_m,
           "S1: widest gap between an overhanging part and the patch --merge_overhang joins it to [m]")
        ->capture_default_str();
    app.add_option("--occlusion_max_gap_m", o.occlusion_max_gap_m,
                   "S1: widest gap between the parts --merge_occluded joins [m]")
        ->capture_default_str();
    app.add_option("--object_leaf_m", o.object_leaf_m,
                   "S1: keep one object point per cube of this side before smoothing [m]; 0 keeps all")
        ->capture_default_str();
    app.add_option("--outlier_neighbors", o.outlier_neighbors, "S1: statistical outlier removal: neighbours")
        ->capture_default_str();
    app.add_option("--outlier_stddev", o.outlier_stddev,
                   "S1: statistical outlier removal: standard deviations")
        ->capture_default_str();
    app.add_option("--smoothing_radius_m", o.smoothing_radius_m,
                   "S1: moving-least-squares radius for smoothing the object [m]; 0: none")
        ->capture_default_str();
    app.add_option("--normal_neighbors", o.normal_neighbors, "S1: neighbours for PCA normal estimation")
        ->capture_default_str();
    app.add_option("--reduced_points", o.reduced_points,
                   "S1: visual observations kept for the GPIS (farthest-point sampling)")
        ->capture_default_str()
        ->check(CLI::Range(1, gpis::Gpis::kMaxRows / 4));  // a point with its normal is 4 rows
  }

  /// Converts --cluster_choice, --segmentation, --nearest_to_C and --crop_box_C into the options; throws
  /// InvalidArgument for an unknown name.
  void Apply() const {
    o_.cluster_choice = perception::ParseClusterChoice(choice_);
    apply_segmentation_();
    o_.merge_occluded = merge_occluded_ == "on";
    o_.merge_hanging = merge_hanging_ == "on";
    o_.merge_overhang = merge_overhang_ == "on";
    if (nearest_) o_.nearest_to_C = *nearest_;
    if (!crop_.empty()) {
      o_.crop_box_C = Eigen::AlignedBox3d(Eigen::Vector3d(crop_[0], crop_[1], crop_[2]),
                                          Eigen::Vector3d(crop_[3], crop_[4], crop_[5]));
    }
  }

 private:
  perception::Segmenter::Options& o_;
  std::string choice_;
  std::function<void()> apply_segmentation_;
  std::string merge_occluded_;
  std::string merge_hanging_;
  std::string merge_overhang_;
  std::optional<Eigen::Vector3d> nearest_;
  std::vector<double> crop_;
};

}  // namespace vhgrasp::cli
