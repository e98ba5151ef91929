#pragma once
/// \file
/// S1 visual perception: table plane, scene frame W and the object's points with outward normals.

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "vhgrasp/core/point_cloud.hpp"
#include "vhgrasp/core/timer.hpp"
#include "vhgrasp/gpis/gpis.hpp"
#include "vhgrasp/perception/symmetry.hpp"

namespace vhgrasp::perception {

/// How the object is chosen among the clusters found above the table.
enum class ClusterChoice { kLargest, kNearest };
std::string_view ToString(ClusterChoice choice);
/// Parses "largest" or "nearest"; throws InvalidArgument otherwise.
ClusterChoice ParseClusterChoice(std::string_view text);

/// How the points above the table are split into objects.
enum class Segmentation {
  kEuclidean,  ///< connected components at cluster_tolerance_m (touching objects become one cluster)
  kLccp,  ///< PCL's supervoxels + locally convex connected patches (Stein et al. 2014): splits at concave
          ///< seams, so touching convex objects come apart
};
std::string_view ToString(Segmentation segmentation);
/// Parses "euclidean" or "lccp"; throws InvalidArgument otherwise.
Segmentation ParseSegmentation(std::string_view text);

/// A plane RANSAC found, whether or not it was chosen as the table.
struct PlaneCandidate {
  Eigen::Vector4d coefficients;  ///< (n, d) in C, n·p + d = 0, unit n pointing to the sensor's side
  std::size_t inliers = 0;       ///< inliers among the downsampled points
  double tilt_deg = 0.0;         ///< angle between n and the up direction
  double sensor_height_m = 0.0;  ///< signed distance of the sensor origin from the plane
  std::size_t points_above = 0;  ///< downsampled points above the plane, over its footprint
  /// The index of a lower plane this one is the top of an object on (Segmenter's "support" rule), or −1.
  int rests_on = -1;
};

/// One cluster of points above the table, in W.
struct ClusterInfo {
  std::size_t points = 0;  ///< downsampled points in the cluster
  Eigen::Vector3d centroid_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d extent_W = Eigen::Vector3d::Zero();  ///< bounding-box side lengths along W's axes [m]
};

/// The result of S1.
struct SegmentedScene {
  Eigen::Vector4d plane_C = Eigen::Vector4d::Zero();  ///< table plane (n, d) in C, n up (toward the sensor)
  Eigen::Isometry3d T_CW = Eigen::Isometry3d::Identity();     ///< scene frame W in C (design §2)
  Eigen::Vector3f sensor_origin_C = Eigen::Vector3f::Zero();  ///< the input cloud's sensor pose, in C
  Eigen::Quaternionf sensor_orientation_C = Eigen::Quaternionf::Identity();
  PointCloud object_W;   ///< the object's points (one per object_leaf_m cube), outward normals, in W
  PointCloud reduced_W;  ///< about Options::reduced_points of them, spread evenly, with normals, in W
  Eigen::Vector3d bbox_min_W = Eigen::Vector3d::Zero();  ///< object bounding box in W [m]
  Eigen::Vector3d bbox_max_W = Eigen::Vector3d::Zero();
  std::vector<PlaneCandidate> planes;                       ///< every plane found, in RANSAC order
  int chosen_plane = -1;                                    ///< index into planes
  std::vector<ClusterInfo> clusters;                        ///< every cluster above the table, largest first
  int chosen_cluster = -1;                                  ///< index into clusters
  std::vector<std::pair<std::string, std::size_t>> counts;  ///< point counts after every step, in order
  Timings timings;                                          ///< per step [ms]
  std::vector<std::string> notes;                           ///< choices made and warnings
  /// Free space the camera saw near the object, with each point's distance to the observed surface: the
  /// GPIS's outside observations beyond the paper's sphere (Options::free_space_points; empty when 0).
  std::vector<gpis::FreeSpacePoint> free_space_W;
  /// The symmetry completion (Options::symmetry): the reduced observations mirrored about the vertical
  /// planes the free space allows, with normals, in W, for the GPIS's completion rows; empty when off or
  /// when no plane was accepted. symmetry_planes: the planes tried.
  PointCloud completion_W;
  std::vector<MirrorPlane> symmetry_planes;
  /// With Options::label_points: for every point of the input cloud, the index into clusters of the cluster
  /// it belongs to (at full resolution: within a voxel diagonal of a clustered downsampled point, above the
  /// table), or −1. Empty otherwise.
  std::vector<int> cluster_of_point;

  Eigen::Vector3d extent_W() const { return bbox_max_W - bbox_min_W; }
  /// The object points in the cloud frame C (what vhgrasp-segment --out writes), sensor pose in C.
  PointCloud ObjectInCloudFrame() const;
  /// One paragraph: plane, object size, counts, timings, notes.
  std::string Report() const;
};

/// The scene frame W of design §2, in C, from the table plane (n, d in C, n up), the object's centroid and
/// the sensor's origin (C): z = n, the origin the centroid dropped onto the plane, x the horizontal direction
/// from the sensor toward the centroid (C's x projected onto the table when the sensor is within 1 cm of
/// straight above it, C's y when C's x is the normal itself), y = z × x. What S1 makes from the object's
/// points and the evaluation from the true mesh. note, when given, is set to the fallback used (empty: none).
Eigen::Isometry3d SceneFrameFrom(const Eigen::Vector4d& plane_C, const Eigen::Vector3d& centroid_C,
                                 const Eigen::Vector3d& sensor_C, std::string* note = nullptr);

/// Segments the object on a table from a scene cloud (design §1 S1; the paper's RANSAC plane + clustering).
/// Steps, one function each: drop non-finite points, optional crop box and range limit; voxel downsampling;
/// RANSAC planes (up to max_planes, largest first); for each, the points above it over its convex footprint;
/// the table: the plane most nearly perpendicular to "up" that has points above it and is a support —
/// among near-parallel planes the one closest to the sensor (a table wins over the floor), unless it is the
/// top of an object resting on a lower plane (see support_fraction); clusters of the points above it
/// (Euclidean or LCCP); parts of one object on either side of an occluder joined; LCCP patches that hang
/// from the patches they touch joined to them (parts cut at a concave junction); the chosen cluster gathered
/// again at full resolution; statistical outlier removal; moving-least-squares smoothing with normals
/// oriented toward the sensor origin; the scene frame W; farthest-point reduction; the free space seen around
/// the object; the symmetry completion. Thread-safe: Run is const and keeps no state.
class Segmenter {
 public:
  struct Options {
    /// Optional crop box in C [m]; points outside are dropped first. Empty: no crop.
    std::optional<Eigen::AlignedBox3d> crop_box_C;
    /// Points farther than this from the sensor origin are dropped [m]; PrimeSense-class sensors reach ~3 m.
    double max_range_m = 3.5;
    /// Voxel size of the downsampled copy used for planes and clustering [m]. 5 mm keeps a 640×480 frame
    /// fast.
    double voxel_leaf_m = 0.005;
    /// RANSAC inlier distance of the table plane [m]; also the height below which points belong to the table.
    double plane_distance_m = 0.01;
    /// RANSAC iterations per plane.
    int plane_max_iterations = 200;
    /// Largest planes extracted before choosing the table (a wall or the floor can be larger).
    int max_planes = 3;
    /// A plane needs at least this fraction of the downsampled points to count, in (0, 1].
    double min_plane_fraction = 0.05;
    /// "Up" in C (need not be unit). Empty: −y of C, which is up for a cloud in a head camera's optical frame
    /// (x right, y down, z forward) looking down at a table. (VIEWPOINT orientations are not used: PCL's
    /// OpenNI grabber writes a 180° turn about x for clouds that are in the optical frame.)
    std::optional<Eigen::Vector3d> up_C;
    /// Planes tilted more than this from up are not tables [deg].
    double max_tilt_deg = 60.0;
    /// Planes within this angle of the least tilted one count as parallel; the one nearest the sensor wins
    /// [deg].
    double parallel_tolerance_deg = 10.0;
    /// Points higher than this above the table are not on it [m].
    double max_height_m = 0.5;
    /// The support rule. A near-parallel plane P nearer the sensor than a lower plane L is the top of an
    /// object resting on L, not the table, when all of: P is less than max_height_m above L; most of P's
    /// inliers lie over L's footprint; and P's inliers and the points above P together are fewer than
    /// support_fraction of the points above L (P carries little of what stands on L: a flat box on the floor
    /// beside tall objects, not a table top with the objects on it). In (0, 1]; 1 rejects any such P that
    /// does not carry all of L's load.
    double support_fraction = 0.5;
    /// How the points above the table are split into objects. LCCP is the default: on the 17 labelled mOSD
    /// scenes it recalls 41 of 46 objects against Euclidean clustering's 35 (docs/benchmarks.md, "S1 on
    /// labelled real scenes"), because touching objects come apart.
    Segmentation segmentation = Segmentation::kLccp;
    /// Euclidean clustering distance [m].
    double cluster_tolerance_m = 0.02;
    /// Smallest cluster, in downsampled points (50 × 5 mm voxels ≈ 12 cm² of visible surface).
    int min_cluster_points = 50;
    /// LCCP: supervoxel seed spacing [m] (the supervoxels' voxels are voxel_leaf_m).
    double lccp_seed_resolution_m = 0.015;
    /// LCCP: two supervoxels are in one patch when their junction is convex or concave by less than this
    /// [deg].
    double lccp_concavity_tolerance_deg = 15.0;
    /// Join clusters that are parts of one object seen on either side of a nearer one: both rest on the
    /// table (their lowest point within occlusion_rest_height_m of it), their tops are at one height (within
    /// 1.5 cm or 10 %), they are 3.5 cm to occlusion_max_gap_m apart, and the gap between them is nowhere
    /// seen empty and at least half of it is hidden from the sensor by a third cluster at least 1 cm nearer.
    bool merge_occluded = true;
    double occlusion_max_gap_m = 0.25;
    double occlusion_rest_height_m = 0.02;
    /// LCCP only: join a patch that hangs from the patches it touches (parts of one object cut at a concave
    /// junction, as a drill's grip): its lowest point more than hanging_rest_height_m above the table and
    /// less than hanging_support_fraction of its lowest centimetre on a patch just below it (the boxes
    /// stacked on others in the mOSD scenes: 39–100 %; a drill's grip: 0–28 %). The table's inliers reach
    /// plane_distance_m, so an object resting on it shows its lowest points just above that.
    bool merge_hanging = true;
    double hanging_rest_height_m = 0.013;
    double hanging_support_fraction = 0.33;
    /// Join a patch resting on the table to the patch b its overhanging part goes on behind: at least
    /// overhang_min_points downsampled points overhang_height_m or more above the table with the table seen
    /// right beneath them (3 cm or more beside the patch's own footprint), within overhang_max_gap_m of b,
    /// the gap seen behind b and nowhere seen empty (a drill standing on its barrel's back: grip and battery
    /// behind the barrel, the grip's junction hidden by it; the generated drills' gaps: 2.7–4.5 cm).
    bool merge_overhang = true;
    double overhang_height_m = 0.025;
    int overhang_min_points = 10;
    double overhang_max_gap_m = 0.06;
    /// How to choose the object among the clusters.
    ClusterChoice cluster_choice = ClusterChoice::kLargest;
    /// For ClusterChoice::kNearest: the point in C [m].
    Eigen::Vector3d nearest_to_C = Eigen::Vector3d::Zero();
    /// If >= 0, take this cluster (0-based, largest first) whatever cluster_choice says.
    int cluster_index = -1;
    /// The object's full-resolution points are thinned to one per cube of this side before outlier removal,
    /// smoothing and normals [m]: a close object otherwise brings tens of thousands of points, 1–2 mm apart,
    /// that add time and no information at the GPIS's and the 9.4 mm voxel view's scales. 0 keeps every
    /// point; otherwise at least 1e-6 m.
    double object_leaf_m = 0.002;
    /// Statistical outlier removal: neighbours and standard-deviation multiplier.
    int outlier_neighbors = 20;
    double outlier_stddev = 2.0;
    /// Radius of the moving-least-squares fit that smooths the object's points [m]; 0: no smoothing.
    double smoothing_radius_m = 0.006;
    /// Neighbours for normal estimation (PCA of the k nearest smoothed points).
    int normal_neighbors = 30;
    /// Points in the reduced set for the GPIS (the paper's ~100).
    int reduced_points = 100;
    /// Free-space candidates for the GPIS (SegmentedScene::free_space_W; the fit uses those its estimate
    /// contradicts, gpis::Gpis::Options::free_space_rows), at most this many; 0: none (the paper's one-view
    /// estimate). Points along the rays from the sensor to the seen table around the object and to the
    /// object's points, inside a box around the object, not behind an observed object point; the seen table
    /// there; and points 2 cm under the table below the seen object. One per 1 cm cube (coarser for an object
    /// over 25 cm: a 25th of its size), at most 8 × this many checked against the object, spread by
    /// farthest-point sampling. In [0, 5000].
    int free_space_points = 1000;
    /// More free-space candidates at the object's foot, at most this many (0: none; free_space_points = 0
    /// turns them off too): 3, 6 and 9 mm up the rays to the seen table within 2 cm (horizontally) of an
    /// observed object point, one per 5 mm cube, not behind an observed point, free_space_min_distance_m from
    /// every one, spread by farthest-point sampling; distances as for the others. The lowest centimetre is
    /// the table band (plane_distance_m), where the GPIS gets no object point, and the 1 cm cells above put
    /// few candidates there: without them a one-view estimate's hidden side flares at the table (the sponge,
    /// 7.9 cm across, read 8.8 cm at its foot). Off by default: 200 (with gpis free_space_rows 400) brings
    /// the validation objects' unseen-side error at 0 touches 5.0 → 4.8 mm and gives the 8 cm jaw candidates
    /// in 4 more sponge scenes, but the five-finger hand's picks lost more scenes than they gained (baseline
    /// 133 → 125 of 200, oracle 182 → 179); the pipeline's second look, where
    /// the first gave no candidate, turns it on (pipeline::Pipeline::Options::retry_foot_points). In [0,
    /// 5000] with free_space_points + free_space_foot_points ≤ 5000.
    int free_space_foot_points = 0;
    /// Free-space points closer than this to an observed object point are not used [m].
    double free_space_min_distance_m = 0.01;
    /// A free-space point's distance (FreeSpacePoint::distance_m, what the GPIS is told of the surface's
    /// distance) is to the nearest observed object point or point of the object's shadow, the space behind
    /// the observed points as the sensor saw them, down to the table (sampled every half cell along the rays
    /// behind the downsampled points), where the hidden side lies; false: to the observed points only (beside
    /// a silhouette that overstates how far the hidden side is).
    bool free_space_shadow = true;
    /// Guess the hidden side by symmetry (SegmentedScene::completion_W; CompleteBySymmetry): mirror planes
    /// are tried against every point of the scene; false: no completion (the paper's one-view estimate).
    bool symmetry = true;
    SymmetryOptions symmetry_options;
    /// Fill SegmentedScene::cluster_of_point (costs a nearest-neighbour query per input point).
    bool label_points = false;

    /// Throws InvalidArgument naming the field, its value and the rule.
    void Validate() const;
  };

  Segmenter();
  explicit Segmenter(Options options);
  const Options& options() const { return options_; }

  /// Segments scene_C. Throws InvalidArgument for an empty cloud and NotFoundError (stage "S1") when no
  /// plane, nothing above it or no cluster large enough is found, saying which step found what.
  SegmentedScene Run(const PointCloud& scene_C) const;

 private:
  Options options_;
};

}  // namespace vhgrasp::perception
