#pragma once
/// \file
/// S3 fusion: a Gaussian Process Implicit Surface over visual points with normals and tactile contacts
/// (Williams & Fitzgibbon 2006; Ottenhaus et al. 2019, §III; design §5). Sign as in the paper: f > 0 inside,
/// f = 0 on the surface, f < 0 outside, so a surface point with outward normal n has ∇f = −s·n.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "vhgrasp/core/contact.hpp"
#include "vhgrasp/core/point_cloud.hpp"
#include "vhgrasp/core/thread_pool.hpp"
#include "vhgrasp/gpis/kernel.hpp"

namespace vhgrasp::gpis {

/// The prior mean the GP models its residual around.
enum class PriorMean {
  kAuto,    ///< kZero for the thin plate, kSphere for the decaying kernels (whose far field returns to the
            ///< prior)
  kZero,    ///< m(x) = 0
  kSphere,  ///< m(x) = (r₀² − ‖x − c‖²)/(2r₀) · s: negative far away, so no phantom surface (Calinon's GPIS
            ///< demo)
};

/// A point known to be outside the object: free space the camera saw through, the table around the object,
/// under the table (perception::SegmentedScene::free_space_W). Gpis::Fit uses those its estimate contradicts.
struct FreeSpacePoint {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  /// A lower bound on the distance to the object's surface [m]: as S1 gives it, to the nearest observed
  /// surface point or point of the object's shadow (under the table: the depth), at most 5 cm.
  double distance_m = 0.0;
};

/// What a query returns.
struct Prediction {
  double mean = 0.0;                                   ///< f(x)
  Eigen::Vector3d gradient = Eigen::Vector3d::Zero();  ///< ∇f(x) (of the posterior mean) [1/m]
  double variance = 0.0;                               ///< posterior variance of f(x), ≥ 0
};

/// What went into a fit and how it went.
struct FitReport {
  int visual_points = 0;       ///< value observations from the visual cloud (after merging)
  int visual_normals = 0;      ///< of which with a gradient observation
  int tactile_points = 0;      ///< value observations from contacts (after merging)
  int tactile_normals = 0;     ///< of which with a gradient observation
  int completion_points = 0;   ///< symmetry-completion observations (with their normals when given)
  int completion_dropped = 0;  ///< completion points dropped near a touch
  int outside_points = 0;      ///< value −1
  int inside_points = 0;       ///< value +1
  int free_space_points = 0;   ///< free-space candidates the first fit contradicted, value −s·margin
  int merged = 0;              ///< surface observations dropped as duplicates of an earlier one
  int rows = 0;                ///< size of the joint covariance matrix
  KernelType kernel = KernelType::kThinPlate;
  double kernel_length_m = 0.0;  ///< R (thin plate) or ℓ
  double signal_variance = 0.0;
  double gradient_slope = 0.0;   ///< s [1/m]
  double served_radius_m = 0.0;  ///< queries beyond this distance from the centre get the far-field rule
  double noise_scale = 1.0;      ///< every noise standard deviation multiplied by this (hyper-parameter fit)
  double log_marginal_likelihood = 0.0;  ///< log p(observations | hyper-parameters)
  int hyperparameter_evaluations = 0;  ///< likelihood evaluations of the hyper-parameter fit (0: not fitted)
  double jitter = 0.0;     ///< added to the diagonal to make the factorization succeed (0: none needed)
  bool used_ldlt = false;  ///< the LLT failed even with jitter and LDLT was used
  double fit_ms = 0.0;
  std::string Report() const;
};

class Model;

/// Builds and fits GPIS models. Stateless: Fit is const and thread-safe.
class Gpis {
 public:
  struct Options {
    KernelType kernel = KernelType::kThinPlate;
    /// ℓ of the squared-exponential and Matérn kernels [m]; 0: half the mean radius of the observations.
    double length_scale_m = 0.0;
    /// σ² of the squared-exponential and Matérn kernels [f²].
    double signal_variance = 1.0;
    /// Thin-plate R [m]; 0: 2 × served radius, the largest distance between two points the GP serves (design
    /// §5).
    double thin_plate_radius_m = 0.0;
    /// The GP serves the ball of (object radius + served_margin_m) around the observations' centroid [m]. The
    /// default covers a 0.6 m cube around a small object and any voxel view (corners 0.26 m from the TCP) of
    /// a grasp near it. Queries beyond it read f = −1 (outside), ∇f = 0 and the prior variance.
    double served_margin_m = 0.47;
    /// s in ∇f = −s·n [1/m]; 0: 1/(outside radius − object radius), so f falls from 0 at the surface to about
    /// −1 at the outside points.
    double gradient_slope = 0.0;
    /// Standard deviations of the observations, in their physical units; they enter the joint covariance as
    /// variances on the diagonal entries of their own rows: (s·σ)² for values, (s·σ_n)² for gradients.
    double visual_noise_m = 0.002;
    double visual_normal_noise_rad = 0.15;
    double tactile_noise_m = 0.002;
    double tactile_normal_noise_rad = 0.2;
    /// The symmetry completion's points (Fit's completion) are guesses: a looser fit, and none within
    /// completion_contact_clearance_m of a touch [m, rad].
    double completion_noise_m = 0.005;
    double completion_normal_noise_rad = 0.3;
    double completion_contact_clearance_m = 0.015;
    /// Standard deviation of the outside (and inside) values [f].
    double outside_noise = 0.1;
    /// Free space (Fit's free_space candidates) as an active constraint: after a first fit, the candidates
    /// it puts inside the object or nearer its surface than their claim, the smaller of free_space_margin_m
    /// and their distance_m, become value observations −s·claim (at most free_space_rows, spread evenly; in
    /// [0, 1000]) and the model is refitted once. A value row cannot say "f < 0"; it says "the surface is
    /// about the claim away", which holds where distance_m bounds the distance to the object from below
    /// (S1's: to the observed points or the object's shadow). 2 cm: on the validation objects at 0 touches 1
    /// and 3 cm gave the same mean unseen-side error within 0.5 mm, 1 cm a larger volume
    /// (docs/benchmarks.md).
    int free_space_rows = 400;
    double free_space_margin_m = 0.02;
    /// Standard deviation of those rows, as a distance [m] (s·σ on the value).
    double free_space_noise_m = 0.005;
    /// Outside points, value −1, on a sphere of outside_radius_factor × the object radius (at least 3 cm
    /// beyond the object), spread by a Fibonacci lattice.
    int outside_points = 26;
    double outside_radius_factor = 2.5;
    /// An inside point, value +1, at the centroid of the observations (off by default: for a thin or concave
    /// object the centroid can lie outside it).
    bool inside_point = false;
    PriorMean prior_mean = PriorMean::kAuto;
    /// Fit the hyper-parameters by maximizing the log marginal likelihood (NLopt, BOBYQA, bounded): ℓ, σ² and
    /// a common noise scale for SE and Matérn, the noise scale alone for the thin plate (its R is fixed by
    /// the served region). The options' values are the starting point.
    bool fit_hyperparameters = false;
    /// Surface observations closer than this to an earlier one are merged into it (the first is kept) [m].
    double merge_distance_m = 1e-4;

    void Validate() const;
  };

  Gpis();
  explicit Gpis(Options options);
  const Options& options() const { return options_; }

  /// Fits the model. visual: points with outward normals (a point without normals gives a value observation
  /// only); contacts: points and optional outward normals, in the same frame. Throws InvalidArgument for no
  /// observation, non-finite input or all points identical, and Error when the covariance cannot be
  /// factorized.
  /// free_space: candidate points known to be outside the object (at most kMaxFreeSpacePoints); see
  /// Options::free_space_rows. completion: guessed surface points with outward normals (S1's symmetry
  /// completion), observed with the completion noise.
  Model Fit(const PointCloud& visual, const std::vector<Contact>& contacts = {},
            const std::vector<FreeSpacePoint>& free_space = {}, const PointCloud& completion = {}) const;

  /// The most rows (values + 3 per gradient) one fit takes before its free-space rows: 4000 rows factorize in
  /// about 10 s and 128 MB; Fit refuses more (InvalidArgument naming the counts).
  static constexpr int kMaxRows = 4000;
  /// The most free-space observations one fit takes (their rows cost O(n³) like every other).
  static constexpr int kMaxFreeSpacePoints = 5000;

 private:
  Options options_;
};

/// A fitted GPIS. Immutable and safe to share between threads (all queries are const).
class Model {
 public:
  /// Plain single-point query: the reference the batched path is tested against.
  Prediction Predict(const Eigen::Vector3d& x) const;
  /// Posterior mean only (cheaper: summed site by site, no cross-covariance and no variance solve).
  double Mean(const Eigen::Vector3d& x) const;
  /// Batched query, the fast path, over fixed chunks of points spread over pool's workers (none: the
  /// calling thread): with a variance, blocked products of the chunk's cross-covariance; without, the mean
  /// and gradient summed site by site (about 4 times faster). Results do not depend on the pool. Pass
  /// nullptr for unwanted outputs.
  void PredictBatch(const Eigen::Matrix3Xd& points, Eigen::VectorXd* mean, Eigen::Matrix3Xd* gradient,
                    Eigen::VectorXd* variance, const ThreadPool* pool = nullptr) const;

  const FitReport& report() const { return report_; }
  const Kernel& kernel() const { return kernel_; }
  /// Centroid c of the surface observations and their mean distance r₀ from it (the prior sphere).
  const Eigen::Vector3d& centre() const { return centre_; }
  double object_radius_m() const { return radius_; }
  double served_radius_m() const { return report_.served_radius_m; }
  /// Value observations (positions and targets), for diagnostics and tests.
  const Eigen::Matrix3Xd& value_sites() const { return value_sites_; }
  const Eigen::VectorXd& value_targets() const { return value_targets_; }
  const Eigen::Matrix3Xd& gradient_sites() const { return gradient_sites_; }
  const Eigen::Matrix3Xd& gradient_targets() const { return gradient_targets_; }

  /// The joint covariance matrix of the observations, noise included (dense, rows × rows; for tests).
  Eigen::MatrixXd Covariance() const;
  /// The joint observation vector (values, then gradients x, y, z per site) minus the prior.
  const Eigen::VectorXd& residual() const { return residual_; }

 private:
  friend class Gpis;
  Model(Kernel kernel) : kernel_(kernel) {}

  double PriorValue(const Eigen::Vector3d& x) const;
  Eigen::Vector3d PriorGradient(const Eigen::Vector3d& x) const;
  /// Cross-covariances of f(x) (row 0) and ∇f(x) (rows 1–3) with every observation.
  void CrossCovariance(const Eigen::Vector3d& x,
                       Eigen::Ref<Eigen::Matrix<double, 4, Eigen::Dynamic>> out) const;

  Kernel kernel_;
  FitReport report_;
  Eigen::Vector3d centre_ = Eigen::Vector3d::Zero();
  double radius_ = 0.0;
  bool sphere_prior_ = false;
  double slope_ = 1.0;
  Eigen::Matrix3Xd value_sites_;
  Eigen::VectorXd value_targets_;
  Eigen::VectorXd value_noise_;  ///< variances
  Eigen::Matrix3Xd gradient_sites_;
  Eigen::Matrix3Xd gradient_targets_;
  Eigen::VectorXd gradient_noise_;  ///< variances, one per site (all three components)
  Eigen::VectorXd residual_;
  Eigen::VectorXd alpha_;  ///< K⁻¹ · residual
  std::shared_ptr<const Eigen::LLT<Eigen::MatrixXd>> llt_;
  std::shared_ptr<const Eigen::LDLT<Eigen::MatrixXd>> ldlt_;
};

}  // namespace vhgrasp::gpis
