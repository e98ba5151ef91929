#include "vhgrasp/gpis/gpis.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <numbers>
#include <sstream>
#include <vector>

#include <nlopt.h>

#include <optional>

#include "core/parallel.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/sampling.hpp"

namespace vhgrasp::gpis {
namespace {

/// Points evaluated together in PredictBatch; fixed, so results never depend on how chunks meet threads.
constexpr Eigen::Index kChunk = 64;

struct Site {
  Eigen::Vector3d p;
  double value;
  double value_noise;  // variance
  bool has_gradient;
  Eigen::Vector3d gradient;
  double gradient_noise;  // variance per component
  bool tactile;
  bool completion = false;  ///< a symmetry-completion point (its own noise)
};

/// The data term of the posterior mean at x, Σᵢ cov(f(x), yᵢ)·αᵢ over the observations y, and, when gradient
/// is given, its gradient Σᵢ cov(∇f(x), yᵢ)·αᵢ: summed site by site with the blocks of kernel.hpp, without
/// forming the 4 × n cross-covariance (what a query without variance needs; 5-7 times faster).
double DataTerm(const Kernel& kernel, const Eigen::Matrix3Xd& value_sites,
                const Eigen::Matrix3Xd& gradient_sites, const Eigen::VectorXd& alpha,
                const Eigen::Vector3d& x, Eigen::Vector3d* gradient) {
  const Eigen::Index nv = value_sites.cols();
  double k = 0.0;
  double g1 = 0.0;
  double g2 = 0.0;
  double f = 0.0;
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
  for (Eigen::Index a = 0; a < nv; ++a) {
    const Eigen::Vector3d d = x - value_sites.col(a);
    kernel.Radial(d.norm(), k, g1, g2);
    f += k * alpha(a);
    if (gradient) g += (g1 * alpha(a)) * d;
  }
  for (Eigen::Index j = 0; j < gradient_sites.cols(); ++j) {
    const Eigen::Vector3d d = x - gradient_sites.col(j);
    kernel.Radial(d.norm(), k, g1, g2);
    const Eigen::Vector3d beta = alpha.segment<3>(nv + 3 * j);
    const double d_beta = d.dot(beta);
    f -= g1 * d_beta;
    if (gradient) g -= g1 * beta + (g2 * d_beta) * d;
  }
  if (gradient) *gradient = g;
  return f;
}

/// n points spread evenly over the unit sphere (Fibonacci lattice).
Eigen::Matrix3Xd FibonacciSphere(int n) {
  Eigen::Matrix3Xd out(3, n);
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    out.col(i) << r * std::cos(golden * i), r * std::sin(golden * i), z;
  }
  return out;
}

void Require(bool ok, const std::string& message) {
  if (!ok) throw InvalidArgument("Gpis::Options::" + message);
}

}  // namespace

std::string FitReport::Report() const {
  std::ostringstream s;
  s << "S3: GPIS (" << ToString(kernel) << ", " << (kernel == KernelType::kThinPlate ? "R" : "l") << " = "
    << std::setprecision(3) << kernel_length_m << " m, s = " << gradient_slope << "/m) from " << visual_points
    << " visual points (" << visual_normals << " normals), " << tactile_points << " touches ("
    << tactile_normals << " normals), " << completion_points << " completion (" << completion_dropped
    << " dropped near touches), " << outside_points << " outside, " << free_space_points << " free-space and "
    << inside_points << " inside points; " << merged << " duplicates merged; " << rows << " rows; jitter "
    << jitter << (used_ldlt ? ", LDLT" : "") << "; " << std::fixed << std::setprecision(1) << fit_ms
    << " ms.";
  return s.str();
}

void Gpis::Options::Validate() const {
  const auto finite_nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  Require(finite_nonneg(length_scale_m),
          "length_scale_m = " + FormatValue(length_scale_m) + "; must be >= 0");
  Require(std::isfinite(signal_variance) && signal_variance > 0.0,
          "signal_variance = " + FormatValue(signal_variance) + "; must be > 0");
  Require(finite_nonneg(thin_plate_radius_m),
          "thin_plate_radius_m = " + FormatValue(thin_plate_radius_m) + "; must be >= 0 (0: automatic)");
  Require(std::isfinite(served_margin_m) && served_margin_m > 0.0,
          "served_margin_m = " + FormatValue(served_margin_m) + "; must be > 0");
  Require(finite_nonneg(gradient_slope) && gradient_slope <= 1e4,
          "gradient_slope = " + FormatValue(gradient_slope) + "; must be in [0, 10000] /m (0: automatic)");
  Require(finite_nonneg(visual_noise_m) && visual_noise_m <= 1.0,
          "visual_noise_m = " + FormatValue(visual_noise_m) + "; must be in [0, 1] m");
  Require(finite_nonneg(visual_normal_noise_rad),
          "visual_normal_noise_rad = " + FormatValue(visual_normal_noise_rad) + "; must be >= 0");
  Require(finite_nonneg(tactile_noise_m) && tactile_noise_m <= 1.0,
          "tactile_noise_m = " + FormatValue(tactile_noise_m) + "; must be in [0, 1] m");
  Require(finite_nonneg(completion_noise_m) && completion_noise_m <= 1.0,
          "completion_noise_m = " + FormatValue(completion_noise_m) + "; must be in [0, 1] m");
  Require(finite_nonneg(completion_normal_noise_rad),
          "completion_normal_noise_rad = " + FormatValue(completion_normal_noise_rad) + "; must be >= 0");
  Require(
      finite_nonneg(completion_contact_clearance_m),
      "completion_contact_clearance_m = " + FormatValue(completion_contact_clearance_m) + "; must be >= 0");
  Require(finite_nonneg(tactile_normal_noise_rad),
          "tactile_normal_noise_rad = " + FormatValue(tactile_normal_noise_rad) + "; must be >= 0");
  Require(finite_nonneg(outside_noise), "outside_noise = " + FormatValue(outside_noise) + "; must be >= 0");
  Require(finite_nonneg(free_space_noise_m),
          "free_space_noise_m = " + FormatValue(free_space_noise_m) + "; must be >= 0");
  Require(std::isfinite(free_space_margin_m) && free_space_margin_m > 0.0,
          "free_space_margin_m = " + FormatValue(free_space_margin_m) + "; must be > 0");
  Require(free_space_rows >= 0 && free_space_rows <= 1000,
          "free_space_rows = " + std::to_string(free_space_rows) + "; must be in [0, 1000]");
  Require(outside_points >= 0 && outside_points <= 1000,
          "outside_points = " + std::to_string(outside_points) + "; must be in [0, 1000]");
  Require(std::isfinite(outside_radius_factor) && outside_radius_factor > 1.0,
          "outside_radius_factor = " + FormatValue(outside_radius_factor) + "; must be > 1");
  Require(finite_nonneg(merge_distance_m),
          "merge_distance_m = " + FormatValue(merge_distance_m) + "; must be >= 0");
}

Gpis::Gpis() : Gpis(Options{}) {}
Gpis::Gpis(Options options) : options_(std::move(options)) { options_.Validate(); }

namespace {

/// Maximizes the log marginal likelihood over log-parameters with NLopt's BOBYQA: derivative-free, bounded,
/// and with two or three parameters it converges in a few dozen evaluations, each one O(n³) factorization —
/// the same order as an analytic gradient, which would need K⁻¹ and a trace per parameter. Thin plate: only
/// the noise scale (R is fixed by the served region, design §5); SE and Matérn: ℓ, σ² and the noise scale.
template <typename Assemble>
void FitHyperparameters(KernelType type, double object_radius, const Assemble& assemble, double& length,
                        double& sigma2, double& noise_scale, int& evaluations) {
  const bool thin_plate = type == KernelType::kThinPlate;
  std::vector<double> x =
      thin_plate ? std::vector<double>{0.0} : std::vector<double>{std::log(length), std::log(sigma2), 0.0};
  std::vector<double> lo =
      thin_plate ? std::vector<double>{std::log(0.1)}
                 : std::vector<double>{std::log(0.1 * object_radius), std::log(1e-2), std::log(0.1)};
  std::vector<double> hi =
      thin_plate ? std::vector<double>{std::log(10.0)}
                 : std::vector<double>{std::log(4.0 * object_radius), std::log(1e2), std::log(10.0)};
  for (std::size_t k = 0; k < x.size(); ++k) x[k] = std::clamp(x[k], lo[k], hi[k]);
  struct Context {
    const Assemble* assemble;
    bool thin_plate;
    double length;
    int evaluations = 0;
  } context{&assemble, thin_plate, length};
  const auto objective = [](unsigned n, const double* p, double* /*gradient*/, void* data) -> double {
    auto* c = static_cast<Context*>(data);
    ++c->evaluations;
    const auto model = c->thin_plate ? (*c->assemble)(c->length, 1.0, std::exp(p[0]))
                                     : (*c->assemble)(std::exp(p[0]), std::exp(p[1]), std::exp(p[n - 1]));
    return model ? -model->report().log_marginal_likelihood : 1e300;
  };
  nlopt_opt opt = nlopt_create(NLOPT_LN_BOBYQA, static_cast<unsigned>(x.size()));
  nlopt_set_lower_bounds(opt, lo.data());
  nlopt_set_upper_bounds(opt, hi.data());
  nlopt_set_min_objective(opt, objective, &context);
  nlopt_set_xtol_abs1(opt, 1e-3);
  nlopt_set_maxeval(opt, 200);
  double value = 0.0;
  const nlopt_result result = nlopt_optimize(opt, x.data(), &value);
  nlopt_destroy(opt);
  evaluations = context.evaluations;
  if (result < 0) return;  // keep the defaults: the caller assembles them and reports failure if any
  if (thin_plate) {
    noise_scale = std::exp(x[0]);
  } else {
    length = std::exp(x[0]);
    sigma2 = std::exp(x[1]);
    noise_scale = std::exp(x[2]);
  }
}

}  // namespace

Model Gpis::Fit(const PointCloud& visual, const std::vector<Contact>& contacts,
                const std::vector<FreeSpacePoint>& free_space, const PointCloud& completion) const {
  const auto start = std::chrono::steady_clock::now();
  const Options& o = options_;
  visual.Validate();
  completion.Validate();

  // Surface observations, duplicates merged (the first kept).
  std::vector<Site> surface;
  int merged = 0;
  const double merge2 = o.merge_distance_m * o.merge_distance_m;
  const auto add = [&](const Eigen::Vector3d& p, const std::optional<Eigen::Vector3d>& n, bool tactile,
                       const std::string& what) {
    if (!p.allFinite()) throw InvalidArgument("Gpis::Fit: " + what + " has a non-finite coordinate");
    if (n && (!n->allFinite() || n->norm() < 0.5)) {
      throw InvalidArgument("Gpis::Fit: " + what + " has a non-finite or zero normal");
    }
    for (const Site& s : surface) {
      if ((s.p - p).squaredNorm() <= merge2) {
        ++merged;
        return;
      }
    }
    surface.push_back({p, 0.0, 0.0, n.has_value(),
                       n ? Eigen::Vector3d(n->normalized()) : Eigen::Vector3d::Zero(), 0.0, tactile});
  };
  for (Eigen::Index i = 0; i < visual.size(); ++i) {
    std::optional<Eigen::Vector3d> n;
    if (visual.has_normals()) n = visual.normals.col(i).cast<double>();
    add(visual.points.col(i).cast<double>(), n, false, "visual point " + std::to_string(i));
  }
  for (std::size_t i = 0; i < contacts.size(); ++i) {
    add(contacts[i].point, contacts[i].normal, true, "contact " + std::to_string(i));
  }
  // The completion is a guess: a touch near it says what is there instead.
  int completion_dropped = 0;
  const double clearance2 = o.completion_contact_clearance_m * o.completion_contact_clearance_m;
  for (Eigen::Index i = 0; i < completion.size(); ++i) {
    const Eigen::Vector3d p = completion.points.col(i).cast<double>();
    const bool near_contact = std::any_of(contacts.begin(), contacts.end(), [&](const Contact& c) {
      return (c.point - p).squaredNorm() < clearance2;
    });
    if (near_contact) {
      ++completion_dropped;
      continue;
    }
    std::optional<Eigen::Vector3d> n;
    if (completion.has_normals()) n = completion.normals.col(i).cast<double>();
    const std::size_t before = surface.size();
    add(p, n, false, "completion point " + std::to_string(i));
    if (surface.size() > before) surface.back().completion = true;
  }
  if (surface.empty()) throw InvalidArgument("Gpis::Fit: no observation (empty cloud and no contacts)");

  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const Site& s : surface) centre += s.p;
  centre /= static_cast<double>(surface.size());
  double mean_radius = 0.0;
  double max_radius = 0.0;
  for (const Site& s : surface) {
    mean_radius += (s.p - centre).norm();
    max_radius = std::max(max_radius, (s.p - centre).norm());
  }
  mean_radius /= static_cast<double>(surface.size());
  if (max_radius < 1e-4) {
    throw InvalidArgument("Gpis::Fit: all " +
                          std::to_string(surface.size() + static_cast<std::size_t>(merged)) +
                          " observations lie within 0.1 mm of one point; a surface needs spread-out points");
  }

  const double outside_radius = std::max(o.outside_radius_factor * max_radius, max_radius + 0.03);
  const double slope = o.gradient_slope > 0.0 ? o.gradient_slope : 1.0 / (outside_radius - mean_radius);
  const double served = max_radius + o.served_margin_m;
  if (served < outside_radius) {
    throw InvalidArgument("Gpis::Options::served_margin_m = " + FormatValue(o.served_margin_m) +
                          " puts the served ball inside the outside points (radius " +
                          FormatValue(outside_radius) + " m)");
  }
  const KernelType type = o.kernel;
  double length = 0.0;
  if (type == KernelType::kThinPlate) {
    length = o.thin_plate_radius_m > 0.0 ? o.thin_plate_radius_m : 2.0 * served;
    if (length < 2.0 * served) {
      throw InvalidArgument("Gpis::Options::thin_plate_radius_m = " + FormatValue(length) +
                            "; must be at least the served diameter " + FormatValue(2.0 * served) +
                            " m (the kernel is no covariance beyond R)");
    }
  } else {
    length = o.length_scale_m > 0.0 ? o.length_scale_m : std::max(0.005, 0.5 * mean_radius);
  }

  // Noise variances on each observation's own rows.
  std::vector<Site> sites = surface;
  FitReport counts;
  for (Site& s : sites) {
    const double sigma =
        s.tactile ? o.tactile_noise_m : (s.completion ? o.completion_noise_m : o.visual_noise_m);
    const double sigma_n = s.tactile
                               ? o.tactile_normal_noise_rad
                               : (s.completion ? o.completion_normal_noise_rad : o.visual_normal_noise_rad);
    s.value_noise = (slope * sigma) * (slope * sigma);
    s.gradient = -slope * s.gradient;  // ∇f = −s·n
    s.gradient_noise = (slope * sigma_n) * (slope * sigma_n);
    if (s.completion) {
      ++counts.completion_points;
    } else {
      (s.tactile ? counts.tactile_points : counts.visual_points)++;
      if (s.has_gradient) (s.tactile ? counts.tactile_normals : counts.visual_normals)++;
    }
  }
  counts.completion_dropped = completion_dropped;
  const Eigen::Matrix3Xd sphere = FibonacciSphere(o.outside_points);
  for (int i = 0; i < o.outside_points; ++i) {
    sites.push_back({centre + outside_radius * sphere.col(i), -1.0, o.outside_noise * o.outside_noise, false,
                     Eigen::Vector3d::Zero(), 0.0, false});
  }
  if (o.inside_point) {
    sites.push_back(
        {centre, 1.0, o.outside_noise * o.outside_noise, false, Eigen::Vector3d::Zero(), 0.0, false});
  }
  if (free_space.size() > static_cast<std::size_t>(kMaxFreeSpacePoints)) {
    throw InvalidArgument("Gpis::Fit: " + std::to_string(free_space.size()) + " free-space points; at most " +
                          std::to_string(kMaxFreeSpacePoints));
  }
  for (std::size_t i = 0; i < free_space.size(); ++i) {
    if (!free_space[i].point.allFinite()) {
      throw InvalidArgument("Gpis::Fit: free-space point " + std::to_string(i) +
                            " has a non-finite coordinate");
    }
  }
  counts.outside_points = o.outside_points;
  counts.inside_points = o.inside_point ? 1 : 0;
  counts.merged = merged;
  {
    std::size_t rows = sites.size();
    for (const Site& st : sites) rows += st.has_gradient ? 3 : 0;
    if (rows > static_cast<std::size_t>(kMaxRows)) {
      throw InvalidArgument(
          "Gpis::Fit: " + std::to_string(rows) + " observation rows (" +
          std::to_string(counts.visual_points) + " visual points, " + std::to_string(counts.tactile_points) +
          " touches, " + std::to_string(o.outside_points) +
          " outside points; each point with a normal is 4 rows), more than the " + std::to_string(kMaxRows) +
          " a fit takes (its time grows with rows³, its memory with rows²): use fewer visual "
          "points (--reduced_points), touches or outside points");
    }
  }
  const bool sphere_prior = o.prior_mean == PriorMean::kSphere ||
                            (o.prior_mean == PriorMean::kAuto && type != KernelType::kThinPlate);

  // One model for given hyper-parameters; nullopt when its covariance cannot be factorized.
  const auto assemble = [&](double kernel_length, double signal_variance,
                            double noise_scale) -> std::optional<Model> {
    Model model(Kernel(type, kernel_length, signal_variance));
    model.centre_ = centre;
    model.radius_ = mean_radius;
    model.slope_ = slope;
    model.sphere_prior_ = sphere_prior;
    const auto nv = static_cast<Eigen::Index>(sites.size());
    Eigen::Index ng = 0;
    for (const Site& st : sites) ng += st.has_gradient;
    model.value_sites_.resize(3, nv);
    model.value_targets_.resize(nv);
    model.value_noise_.resize(nv);
    model.gradient_sites_.resize(3, ng);
    model.gradient_targets_.resize(3, ng);
    model.gradient_noise_.resize(ng);
    const double noise2 = noise_scale * noise_scale;
    Eigen::Index g = 0;
    for (Eigen::Index i = 0; i < nv; ++i) {
      const Site& st = sites[static_cast<std::size_t>(i)];
      model.value_sites_.col(i) = st.p;
      model.value_targets_(i) = st.value;
      model.value_noise_(i) = noise2 * st.value_noise;
      if (st.has_gradient) {
        model.gradient_sites_.col(g) = st.p;
        model.gradient_targets_.col(g) = st.gradient;
        model.gradient_noise_(g) = noise2 * st.gradient_noise;
        ++g;
      }
    }
    // Residual of the observations around the prior mean.
    const Eigen::Index n = nv + 3 * ng;
    model.residual_.resize(n);
    for (Eigen::Index i = 0; i < nv; ++i) {
      model.residual_(i) = model.value_targets_(i) - model.PriorValue(model.value_sites_.col(i));
    }
    for (Eigen::Index k = 0; k < ng; ++k) {
      model.residual_.segment<3>(nv + 3 * k) =
          model.gradient_targets_.col(k) - model.PriorGradient(model.gradient_sites_.col(k));
    }
    // Factorize, with growing jitter when the matrix is numerically not positive definite.
    Eigen::MatrixXd K = model.Covariance();
    const double scale = K.diagonal().cwiseAbs().mean();
    double jitter = 0.0;
    auto llt = std::make_shared<Eigen::LLT<Eigen::MatrixXd>>();
    for (int attempt = 0; attempt < 6; ++attempt) {
      llt->compute(K);
      if (llt->info() == Eigen::Success) break;
      const double next = scale * std::pow(10.0, -12 + 2 * attempt);
      K.diagonal().array() += next - jitter;
      jitter = next;
    }
    FitReport& r = model.report_;
    r = counts;
    r.jitter = jitter;
    double log_det = 0.0;
    if (llt->info() == Eigen::Success) {
      model.alpha_ = llt->solve(model.residual_);
      model.llt_ = llt;
      log_det = 2.0 * llt->matrixLLT().diagonal().array().log().sum();
    } else {
      auto ldlt = std::make_shared<Eigen::LDLT<Eigen::MatrixXd>>(K);
      if (ldlt->info() != Eigen::Success || !ldlt->isPositive() || (ldlt->vectorD().array() <= 0.0).any()) {
        return std::nullopt;
      }
      model.alpha_ = ldlt->solve(model.residual_);
      model.ldlt_ = ldlt;
      r.used_ldlt = true;
      log_det = ldlt->vectorD().array().log().sum();
    }
    if (!model.alpha_.allFinite()) return std::nullopt;
    r.rows = static_cast<int>(n);
    r.kernel = type;
    r.kernel_length_m = kernel_length;
    r.signal_variance = type == KernelType::kThinPlate ? std::pow(kernel_length, 3) : signal_variance;
    r.noise_scale = noise_scale;
    r.gradient_slope = slope;
    r.served_radius_m = served;
    r.log_marginal_likelihood = -0.5 * model.residual_.dot(model.alpha_) - 0.5 * log_det -
                                0.5 * static_cast<double>(n) * std::log(2.0 * std::numbers::pi);
    return model;
  };

  double best_length = length;
  double best_sigma2 = o.signal_variance;
  double best_noise = 1.0;
  int evaluations = 0;
  if (o.fit_hyperparameters) {
    FitHyperparameters(type, mean_radius, assemble, best_length, best_sigma2, best_noise, evaluations);
  }
  std::optional<Model> model = assemble(best_length, best_sigma2, best_noise);
  // Free space as an active constraint: the candidates the estimate puts inside the object, or closer to its
  // surface than their claim (free_space_margin_m, or their distance to where the object may be when that is
  // smaller), become value rows −s·claim (the surface passes at least the claim in front of them), spread by
  // farthest-point sampling up to free_space_rows, and the model is refitted once with the same
  // hyper-parameters. Candidates the estimate already leaves outside add nothing.
  if (model && !free_space.empty() && o.free_space_rows > 0) {
    std::vector<Eigen::Vector3d> violated;
    std::vector<double> claims;
    for (const FreeSpacePoint& f : free_space) {
      // A candidate nearer the observed surface (or the object's shadow) than the margin claims only its own
      // distance.
      const double claim = -slope * std::clamp(f.distance_m, 1e-4, o.free_space_margin_m);
      if (model->Mean(f.point) > claim) {
        violated.push_back(f.point);
        claims.push_back(claim);
      }
    }
    if (!violated.empty()) {
      Eigen::Matrix3Xf spread(3, static_cast<Eigen::Index>(violated.size()));
      for (std::size_t k = 0; k < violated.size(); ++k)
        spread.col(static_cast<Eigen::Index>(k)) = violated[k].cast<float>();
      const std::vector<int> chosen = FarthestPointSample(spread, o.free_space_rows);
      const double variance = (slope * o.free_space_noise_m) * (slope * o.free_space_noise_m);
      for (int k : chosen) {
        const auto i = static_cast<std::size_t>(k);
        sites.push_back({violated[i], claims[i], variance, false, Eigen::Vector3d::Zero(), 0.0, false});
      }
      counts.free_space_points = static_cast<int>(chosen.size());
      model = assemble(best_length, best_sigma2, best_noise);
    }
  }
  if (!model) {
    throw Error("Gpis::Fit: the " + std::to_string(sites.size()) +
                "-site covariance matrix is not positive definite even with jitter (" +
                std::to_string(counts.visual_points + counts.tactile_points) +
                " surface observations); raise the observation noise or merge_distance_m");
  }
  model->report_.hyperparameter_evaluations = evaluations;
  model->report_.fit_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return std::move(*model);
}

double Model::PriorValue(const Eigen::Vector3d& x) const {
  if (!sphere_prior_) return 0.0;
  return slope_ * (radius_ * radius_ - (x - centre_).squaredNorm()) / (2.0 * radius_);
}

Eigen::Vector3d Model::PriorGradient(const Eigen::Vector3d& x) const {
  if (!sphere_prior_) return Eigen::Vector3d::Zero();
  return -slope_ * (x - centre_) / radius_;
}

Eigen::MatrixXd Model::Covariance() const {
  const Eigen::Index nv = value_sites_.cols();
  const Eigen::Index ng = gradient_sites_.cols();
  Eigen::MatrixXd K(nv + 3 * ng, nv + 3 * ng);
  double k = 0.0;
  double g1 = 0.0;
  double g2 = 0.0;
  for (Eigen::Index a = 0; a < nv; ++a) {
    for (Eigen::Index b = 0; b <= a; ++b) {
      kernel_.Radial((value_sites_.col(a) - value_sites_.col(b)).norm(), k, g1, g2);
      K(a, b) = K(b, a) = k;
    }
    K(a, a) += value_noise_(a);
    for (Eigen::Index j = 0; j < ng; ++j) {
      // cov(f(a), ∂f(b)/∂b) = −g1 x with x = a − b.
      const Eigen::Vector3d x = value_sites_.col(a) - gradient_sites_.col(j);
      kernel_.Radial(x.norm(), k, g1, g2);
      K.block<1, 3>(a, nv + 3 * j) = -g1 * x.transpose();
      K.block<3, 1>(nv + 3 * j, a) = -g1 * x;
    }
  }
  for (Eigen::Index i = 0; i < ng; ++i) {
    for (Eigen::Index j = 0; j <= i; ++j) {
      const Eigen::Vector3d x = gradient_sites_.col(i) - gradient_sites_.col(j);
      kernel_.Radial(x.norm(), k, g1, g2);
      const Eigen::Matrix3d block = -(g1 * Eigen::Matrix3d::Identity() + g2 * x * x.transpose());
      K.block<3, 3>(nv + 3 * i, nv + 3 * j) = block;
      K.block<3, 3>(nv + 3 * j, nv + 3 * i) = block.transpose();
    }
    K.block<3, 3>(nv + 3 * i, nv + 3 * i).diagonal().array() += gradient_noise_(i);
  }
  return K;
}

void Model::CrossCovariance(const Eigen::Vector3d& x,
                            Eigen::Ref<Eigen::Matrix<double, 4, Eigen::Dynamic>> out) const {
  const Eigen::Index nv = value_sites_.cols();
  double k = 0.0;
  double g1 = 0.0;
  double g2 = 0.0;
  for (Eigen::Index a = 0; a < nv; ++a) {
    const Eigen::Vector3d d = x - value_sites_.col(a);
    kernel_.Radial(d.norm(), k, g1, g2);
    out(0, a) = k;                   // cov(f(x), f(a))
    out.block<3, 1>(1, a) = g1 * d;  // cov(∇f(x), f(a))
  }
  for (Eigen::Index j = 0; j < gradient_sites_.cols(); ++j) {
    const Eigen::Vector3d d = x - gradient_sites_.col(j);
    kernel_.Radial(d.norm(), k, g1, g2);
    out.block<1, 3>(0, nv + 3 * j) = -g1 * d.transpose();  // cov(f(x), ∇f(b))
    out.block<3, 3>(1, nv + 3 * j) = -(g1 * Eigen::Matrix3d::Identity() + g2 * d * d.transpose());
  }
}

Prediction Model::Predict(const Eigen::Vector3d& x) const {
  Prediction p;
  double k0 = 0.0;
  double g1 = 0.0;
  double g2 = 0.0;
  kernel_.Radial(0.0, k0, g1, g2);
  if ((x - centre_).norm() > served_radius_m()) {  // the far-field rule (design §5)
    p.mean = -1.0;
    p.variance = k0;
    return p;
  }
  Eigen::Matrix<double, 4, Eigen::Dynamic> c(4, alpha_.size());
  CrossCovariance(x, c);
  p.mean = PriorValue(x) + c.row(0).dot(alpha_);
  p.gradient = PriorGradient(x) + c.bottomRows<3>() * alpha_;
  const Eigen::VectorXd kx = c.row(0).transpose();
  const Eigen::VectorXd w = llt_ ? Eigen::VectorXd(llt_->solve(kx)) : Eigen::VectorXd(ldlt_->solve(kx));
  p.variance = std::max(0.0, k0 - kx.dot(w));
  return p;
}

double Model::Mean(const Eigen::Vector3d& x) const {
  if ((x - centre_).norm() > served_radius_m()) return -1.0;
  return PriorValue(x) + DataTerm(kernel_, value_sites_, gradient_sites_, alpha_, x, nullptr);
}

void Model::PredictBatch(const Eigen::Matrix3Xd& points, Eigen::VectorXd* mean, Eigen::Matrix3Xd* gradient,
                         Eigen::VectorXd* variance, const ThreadPool* pool) const {
  const Eigen::Index m = points.cols();
  const Eigen::Index n = alpha_.size();
  if (mean) mean->resize(m);
  if (gradient) gradient->resize(3, m);
  if (variance) variance->resize(m);
  double k0 = 0.0;
  double g1 = 0.0;
  double g2 = 0.0;
  kernel_.Radial(0.0, k0, g1, g2);
  const Eigen::Index chunks = (m + kChunk - 1) / kChunk;
  if (!variance) {  // mean and gradient alone: summed site by site, no products over the chunk
    detail::ParallelFor(pool, chunks, [&](int, long long chunk) {
      const Eigen::Index begin = static_cast<Eigen::Index>(chunk) * kChunk;
      const Eigen::Index end = std::min(begin + kChunk, m);
      for (Eigen::Index i = begin; i < end; ++i) {
        const Eigen::Vector3d x = points.col(i);
        if ((x - centre_).norm() > served_radius_m()) {  // the far-field rule (design §5)
          if (mean) (*mean)(i) = -1.0;
          if (gradient) gradient->col(i).setZero();
          continue;
        }
        Eigen::Vector3d g;
        const double f = DataTerm(kernel_, value_sites_, gradient_sites_, alpha_, x, gradient ? &g : nullptr);
        if (mean) (*mean)(i) = PriorValue(x) + f;
        if (gradient) gradient->col(i) = PriorGradient(x) + g;
      }
    });
    return;
  }
  const auto run_chunk = [&](Eigen::Index chunk, Eigen::MatrixXd& kstar, Eigen::MatrixXd& gstar) {
    const Eigen::Index begin = chunk * kChunk;
    const Eigen::Index count = std::min(kChunk, m - begin);
    kstar.resize(n, count);  // columns: cov(f(x_i), observations)
    gstar.resize(3 * count, n);
    Eigen::Matrix<double, 4, Eigen::Dynamic> c(4, n);
    for (Eigen::Index i = 0; i < count; ++i) {
      CrossCovariance(points.col(begin + i), c);
      kstar.col(i) = c.row(0).transpose();
      gstar.middleRows<3>(3 * i) = c.bottomRows<3>();
    }
    const Eigen::VectorXd f = kstar.transpose() * alpha_;
    const Eigen::VectorXd grad = gstar * alpha_;
    Eigen::VectorXd var;
    if (variance) {
      if (llt_) {
        const Eigen::MatrixXd v = llt_->matrixL().solve(kstar);
        var = (k0 - v.colwise().squaredNorm().array()).max(0.0).matrix().transpose();
      } else {
        const Eigen::MatrixXd w = ldlt_->solve(kstar);
        var = (k0 - (kstar.array() * w.array()).colwise().sum()).max(0.0).matrix().transpose();
      }
    }
    for (Eigen::Index i = 0; i < count; ++i) {
      const Eigen::Vector3d x = points.col(begin + i);
      const bool far = (x - centre_).norm() > served_radius_m();
      if (mean) (*mean)(begin + i) = far ? -1.0 : PriorValue(x) + f(i);
      if (gradient) {
        gradient->col(begin + i) =
            far ? Eigen::Vector3d::Zero() : Eigen::Vector3d(PriorGradient(x) + grad.segment<3>(3 * i));
      }
      if (variance) (*variance)(begin + i) = far ? k0 : var(i);
    }
  };
  // One scratch pair per worker, reused over its chunks.
  const int workers = detail::Workers(pool);
  std::vector<Eigen::MatrixXd> kstar(static_cast<std::size_t>(workers));
  std::vector<Eigen::MatrixXd> gstar(static_cast<std::size_t>(workers));
  detail::ParallelFor(pool, chunks, [&](int t, long long chunk) {
    run_chunk(static_cast<Eigen::Index>(chunk), kstar[static_cast<std::size_t>(t)],
              gstar[static_cast<std::size_t>(t)]);
  });
}

}  // namespace vhgrasp::gpis
