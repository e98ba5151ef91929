#include "vhgrasp/gpis/gpis.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <numbers>

#include "test_util.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/random.hpp"

namespace vhgrasp::gpis {
namespace {
using testing::ExpectThrowWith;

const KernelType kAllKernels[] = {KernelType::kThinPlate, KernelType::kSquaredExponential,
                                  KernelType::kMatern52};

double RelativeError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / std::max(1e-300, std::max(a.norm(), b.norm()));
}

TEST(Kernel, GradientAndHessianMatchCentralFiniteDifferences) {
  Rng rng(1);
  for (KernelType type : kAllKernels) {
    const Kernel kernel(type, type == KernelType::kThinPlate ? 1.0 : 0.05, 1.3);
    for (int trial = 0; trial < 50; ++trial) {
      const double r = type == KernelType::kThinPlate ? rng.Uniform(0.01, 0.9) : rng.Uniform(0.002, 0.15);
      const Eigen::Vector3d x = r * rng.UnitVector();
      const double h = 1e-6 * std::max(r, 1e-3);
      Eigen::Vector3d fd_gradient;
      Eigen::Matrix3d fd_hessian;
      for (int i = 0; i < 3; ++i) {
        const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(i);
        fd_gradient(i) = (kernel.Value(x + e) - kernel.Value(x - e)) / (2 * h);
        fd_hessian.col(i) = (kernel.Gradient(x + e) - kernel.Gradient(x - e)) / (2 * h);
      }
      EXPECT_LT(RelativeError(kernel.Gradient(x), fd_gradient), 1e-5) << ToString(type) << " r = " << r;
      EXPECT_LT(RelativeError(kernel.Hessian(x), fd_hessian), 1e-5) << ToString(type) << " r = " << r;
    }
  }
}

TEST(Kernel, GradientVarianceAtZeroIsPositive) {
  // cov(∇f(a), ∇f(a)) = −∂²k/∂x∂xᵀ at x = 0: 6R·I for the thin plate (the sign a public implementation got
  // wrong).
  EXPECT_TRUE((-Kernel(KernelType::kThinPlate, 0.8).Hessian(Eigen::Vector3d::Zero()))
                  .isApprox(6 * 0.8 * Eigen::Matrix3d::Identity()));
  EXPECT_TRUE((-Kernel(KernelType::kSquaredExponential, 0.1, 2.0).Hessian(Eigen::Vector3d::Zero()))
                  .isApprox(2.0 / 0.01 * Eigen::Matrix3d::Identity()));
  EXPECT_TRUE((-Kernel(KernelType::kMatern52, 0.1, 2.0).Hessian(Eigen::Vector3d::Zero()))
                  .isApprox(2.0 * 5.0 / (3 * 0.01) * Eigen::Matrix3d::Identity()));
  // The thin plate vanishes, with its derivatives, at and beyond R.
  const Kernel tp(KernelType::kThinPlate, 0.5);
  EXPECT_NEAR(tp.Value(Eigen::Vector3d(0.5, 0, 0)), 0.0, 1e-15);
  EXPECT_EQ(tp.Value(Eigen::Vector3d(0.7, 0, 0)), 0.0);
  EXPECT_NEAR(tp.Gradient(Eigen::Vector3d(0.4999999, 0, 0)).norm(), 0.0, 1e-5);
  ExpectThrowWith<InvalidArgument>([] { Kernel(KernelType::kMatern52, -1.0); }, {"length_m = -1", "> 0"});
  EXPECT_EQ(ParseKernelType("matern52"), KernelType::kMatern52);
  ExpectThrowWith<InvalidArgument>([] { ParseKernelType("rbf"); }, {"'rbf'", "thin_plate, se or matern52"});
}

/// Points on a sphere of radius r around c with outward normals; front = only the half facing −x (a camera at
/// −x).
PointCloud SpherePoints(int n, double r, const Eigen::Vector3d& c, bool front_only, std::uint64_t seed = 3) {
  Rng rng(seed);
  PointCloud cloud;
  cloud.points.resize(3, n);
  cloud.normals.resize(3, n);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d u = rng.UnitVector();
    if (front_only && u.x() > 0) u.x() = -u.x();
    cloud.points.col(i) = (c + r * u).cast<float>();
    cloud.normals.col(i) = u.cast<float>();
  }
  return cloud;
}

TEST(Gpis, PosteriorMeanGradientMatchesFiniteDifferencesOfTheMean) {
  const PointCloud cloud = SpherePoints(40, 0.05, Eigen::Vector3d(0.1, 0.2, 0.3), false);
  Rng rng(4);
  for (KernelType type : kAllKernels) {
    Gpis::Options o;
    o.kernel = type;
    const Model model = Gpis(o).Fit(cloud);
    for (int t = 0; t < 20; ++t) {
      const Eigen::Vector3d x = Eigen::Vector3d(0.1, 0.2, 0.3) + rng.Uniform(0.0, 0.12) * rng.UnitVector();
      const double h = 1e-6;
      Eigen::Vector3d fd;
      for (int i = 0; i < 3; ++i) {
        const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(i);
        fd(i) = (model.Mean(x + e) - model.Mean(x - e)) / (2 * h);
      }
      EXPECT_LT(RelativeError(model.Predict(x).gradient, fd), 1e-5) << ToString(type);
    }
  }
}

TEST(Gpis, InterpolatesNoiseFreeObservations) {
  const PointCloud cloud = SpherePoints(60, 0.05, Eigen::Vector3d::Zero(), false);
  for (KernelType type : kAllKernels) {
    Gpis::Options o;
    o.kernel = type;
    o.visual_noise_m = 1e-7;
    o.visual_normal_noise_rad = 1e-7;
    o.outside_noise = 1e-6;
    const Model model = Gpis(o).Fit(cloud);
    const double s = model.report().gradient_slope;
    for (Eigen::Index i = 0; i < cloud.size(); ++i) {
      const Prediction p = model.Predict(cloud.points.col(i).cast<double>());
      EXPECT_LT(std::abs(p.mean), 1e-3) << ToString(type);
      EXPECT_LT((p.gradient + s * cloud.normals.col(i).cast<double>()).norm(), 1e-3 * s) << ToString(type);
    }
  }
}

TEST(Gpis, VarianceIsNonNegativeOverTheServedCubeAndSmallestAtObservations) {
  const PointCloud cloud = SpherePoints(100, 0.05, Eigen::Vector3d::Zero(), true);
  for (KernelType type : kAllKernels) {
    const Model model = Gpis(Gpis::Options{.kernel = type}).Fit(cloud);
    double at_observations = 0.0;
    for (Eigen::Index i = 0; i < cloud.size(); ++i) {
      at_observations = std::max(at_observations, model.Predict(cloud.points.col(i).cast<double>()).variance);
    }
    Eigen::Matrix3Xd grid(3, 11 * 11 * 11);
    int k = 0;
    for (int a = 0; a <= 10; ++a)
      for (int b = 0; b <= 10; ++b)
        for (int c = 0; c <= 10; ++c)
          grid.col(k++) = Eigen::Vector3d(a, b, c) * 0.06 - Eigen::Vector3d::Constant(0.3);
    Eigen::VectorXd variance;
    model.PredictBatch(grid, nullptr, nullptr, &variance);
    EXPECT_GE(variance.minCoeff(), 0.0) << ToString(type);
    // Away from the data (the cube's corners, 0.5 m off) the variance is far above its value at any
    // observation.
    EXPECT_GT(variance(0), 10 * at_observations) << ToString(type);
  }
}

TEST(Gpis, FastPathMatchesADenseTextbookPosterior) {
  const PointCloud cloud = SpherePoints(30, 0.05, Eigen::Vector3d::Zero(), false);
  Gpis::Options o;
  o.kernel = KernelType::kSquaredExponential;
  o.visual_noise_m = 0.005;  // well conditioned
  o.visual_normal_noise_rad = 0.3;
  const Model model = Gpis(o).Fit(cloud);
  const Eigen::MatrixXd K = model.Covariance();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(K);
  const double condition = svd.singularValues()(0) / svd.singularValues().tail<1>()(0);
  std::cout << "[ info ] covariance " << K.rows() << " rows, condition number " << condition << "\n";
  const Eigen::MatrixXd Kinv = K.inverse();
  Rng rng(8);
  Eigen::Matrix3Xd x(3, 200);
  for (int i = 0; i < 200; ++i) x.col(i) = rng.Uniform(0.0, 0.15) * rng.UnitVector();
  Eigen::VectorXd mean;
  Eigen::VectorXd variance;
  model.PredictBatch(x, &mean, nullptr, &variance);
  for (int i = 0; i < 200; ++i) {
    // k* by the textbook covariance of f(x) with each observation, from finite-free closed forms.
    const Eigen::Vector3d p = x.col(i);
    Eigen::VectorXd kstar(K.rows());
    const Eigen::Index nv = model.value_sites().cols();
    for (Eigen::Index a = 0; a < nv; ++a) kstar(a) = model.kernel().Value(p - model.value_sites().col(a));
    for (Eigen::Index j = 0; j < model.gradient_sites().cols(); ++j) {
      kstar.segment<3>(nv + 3 * j) = -model.kernel().Gradient(p - model.gradient_sites().col(j));
    }
    const double r0 = model.object_radius_m();
    const double prior =
        model.report().gradient_slope * (r0 * r0 - (p - model.centre()).squaredNorm()) / (2 * r0);
    const double textbook_mean = prior + kstar.dot(Kinv * model.residual());
    const double textbook_var = model.kernel().signal_variance() - kstar.dot(Kinv * kstar);
    EXPECT_NEAR(mean(i), textbook_mean, 1e-6 * std::max(1.0, std::abs(textbook_mean)));
    EXPECT_NEAR(variance(i), textbook_var, 1e-6 * std::max(1e-3, textbook_var));
  }
}

TEST(Gpis, BatchedPathAgreesWithSinglePointsAndIgnoresTheThreadCount) {
  const PointCloud cloud = SpherePoints(80, 0.05, Eigen::Vector3d(0, 0, 0.05), true);
  std::vector<Contact> touch(1);
  touch[0].point = Eigen::Vector3d(0.05, 0, 0.05);
  const Model model = Gpis().Fit(cloud, touch);
  Rng rng(9);
  Eigen::Matrix3Xd x(3, 300);
  for (int i = 0; i < 300; ++i)
    x.col(i) = Eigen::Vector3d(0, 0, 0.05) + rng.Uniform(0.0, 0.6) * rng.UnitVector();
  Eigen::VectorXd m1, v1, m2, v2;
  Eigen::Matrix3Xd g1, g2;
  const ThreadPool pool(2);
  model.PredictBatch(x, &m1, &g1, &v1);
  model.PredictBatch(x, &m2, &g2, &v2, &pool);
  EXPECT_EQ(m1, m2);  // bitwise: fixed chunks
  EXPECT_EQ(g1, g2);
  EXPECT_EQ(v1, v2);
  for (int i = 0; i < 300; ++i) {
    const Prediction p = model.Predict(x.col(i));
    EXPECT_NEAR(m1(i), p.mean, 1e-9);
    EXPECT_LT((g1.col(i) - p.gradient).norm(), 1e-8);
    EXPECT_NEAR(v1(i), p.variance, 1e-9 * std::max(1.0, p.variance));
  }
  // Beyond the served ball the far-field rule answers.
  const Prediction far = model.Predict(Eigen::Vector3d(5, 0, 0));
  EXPECT_EQ(far.mean, -1.0);
  EXPECT_TRUE(far.gradient.isZero());
}

TEST(Gpis, MeanAndGradientWithoutVarianceAgreeWithTheFullCrossCovariance) {
  // Without a variance PredictBatch and Mean sum site by site instead of forming the cross-covariance; the
  // full single-point query is the reference, for every kernel, with touches (value-only sites) in the fit.
  const PointCloud cloud = SpherePoints(60, 0.05, Eigen::Vector3d(0.1, 0, 0.05), true);
  std::vector<Contact> touches(2);
  touches[0].point = Eigen::Vector3d(0.15, 0, 0.05);
  touches[1].point = Eigen::Vector3d(0.1, 0.05, 0.05);
  touches[1].normal = Eigen::Vector3d(0, 1, 0);
  for (const KernelType type :
       {KernelType::kThinPlate, KernelType::kSquaredExponential, KernelType::kMatern52}) {
    Gpis::Options o;
    o.kernel = type;
    const Model model = Gpis(o).Fit(cloud, touches);
    Rng rng(10);
    Eigen::Matrix3Xd x(3, 400);
    for (int i = 0; i < 400; ++i)
      x.col(i) =
          Eigen::Vector3d(0.1, 0, 0.05) + rng.Uniform(0.0, 1.5 * model.served_radius_m()) * rng.UnitVector();
    Eigen::VectorXd mean, mean_alone;
    Eigen::Matrix3Xd gradient;
    const ThreadPool pool(2);
    model.PredictBatch(x, &mean, &gradient, nullptr, &pool);
    model.PredictBatch(x, &mean_alone, nullptr, nullptr);
    int far = 0;
    for (int i = 0; i < 400; ++i) {
      const Prediction p = model.Predict(x.col(i));
      const double scale = std::max(1e-3, std::abs(p.mean));
      EXPECT_NEAR(mean(i), p.mean, 1e-10 * scale) << ToString(type) << " point " << i;
      EXPECT_EQ(mean_alone(i), mean(i));
      EXPECT_EQ(model.Mean(x.col(i)), mean(i));
      EXPECT_LT((gradient.col(i) - p.gradient).norm(), 1e-9 * std::max(1.0, p.gradient.norm()))
          << ToString(type) << " point " << i;
      far += p.mean == -1.0;
    }
    EXPECT_GT(far, 0) << "some points beyond the served ball";
    EXPECT_LT(far, 300);
  }
}

/// The radius at which f crosses 0 along direction u from the centre (bisection), for a sphere-like estimate.
double ZeroRadius(const Model& model, const Eigen::Vector3d& c, const Eigen::Vector3d& u) {
  double lo = 0.0;
  double hi = 0.15;
  for (int i = 0; i < 50; ++i) {
    const double mid = 0.5 * (lo + hi);
    (model.Mean(c + mid * u) > 0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

TEST(Gpis, FrontHalfOfASphereIsRecoveredAndATouchOnTheBackHelps) {
  const Eigen::Vector3d c(0.0, 0.0, 0.05);
  const double r = 0.05;
  const PointCloud front = SpherePoints(100, r, c, true);
  const Model seen = Gpis().Fit(front);
  Rng rng(12);
  double front_error = 0.0;
  double back_error = 0.0;
  double front_var = 0.0;
  double back_var = 0.0;
  const int n = 200;
  std::vector<Eigen::Vector3d> back_dirs;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d u = rng.UnitVector();
    const bool is_front = u.x() < 0;
    const double e = std::abs(ZeroRadius(seen, c, u) - r);
    const double v = seen.Predict(c + r * u).variance;
    (is_front ? front_error : back_error) += e;
    (is_front ? front_var : back_var) += v;
    if (!is_front) back_dirs.push_back(u);
  }
  const int back_n = static_cast<int>(back_dirs.size());
  front_error /= n - back_n;
  back_error /= back_n;
  front_var /= n - back_n;
  back_var /= back_n;
  std::cout << "[ info ] front error " << front_error * 1000 << " mm, back error " << back_error * 1000
            << " mm; variance front " << front_var << ", back " << back_var << "\n";
  EXPECT_LT(front_error, 0.002);
  EXPECT_GT(back_var, front_var);

  std::vector<Contact> touch(1);
  touch[0].point = c + Eigen::Vector3d(r, 0, 0);  // the far pole
  const Model touched = Gpis().Fit(front, touch);
  double touched_error = 0.0;
  for (const auto& u : back_dirs) touched_error += std::abs(ZeroRadius(touched, c, u) - r);
  touched_error /= back_n;
  std::cout << "[ info ] back error with one touch " << touched_error * 1000 << " mm\n";
  EXPECT_LT(touched_error, back_error);
}

/// The faces of a flat box a camera at −x, above, sees (top and front), with outward normals.
PointCloud SeenFacesOfAFlatBox(const Eigen::Vector3d& half, const Eigen::Vector3d& centre, int n) {
  Rng rng(5);
  PointCloud cloud;
  cloud.points.resize(3, n);
  cloud.normals.resize(3, n);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d u(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    Eigen::Vector3d normal;
    if (i % 3 == 0) {  // the front face, x = −half
      u.x() = -1.0;
      normal = -Eigen::Vector3d::UnitX();
    } else {  // the top
      u.z() = 1.0;
      normal = Eigen::Vector3d::UnitZ();
    }
    cloud.points.col(i) = (centre + u.cwiseProduct(half)).cast<float>();
    cloud.normals.col(i) = normal.cast<float>();
  }
  return cloud;
}

TEST(Gpis, FreeSpaceTheEstimateContradictsBoundsTheHiddenSide) {
  // A 10 × 10 × 3 cm box seen from the front and above; free space in a shell 1.5–3 cm around it (what rays
  // to the table around it show), each point with its distance to the nearest observed point, as S1 gives.
  const Eigen::Vector3d half(0.05, 0.05, 0.015);
  const Eigen::Vector3d centre(0.0, 0.0, 0.015);
  const PointCloud seen = SeenFacesOfAFlatBox(half, centre, 150);
  const auto box_distance = [&](const Eigen::Vector3d& p) {
    return ((p - centre).cwiseAbs() - half).cwiseMax(0.0).norm();
  };
  std::vector<FreeSpacePoint> free_space;
  for (double x = -0.09; x <= 0.09; x += 0.01) {
    for (double y = -0.09; y <= 0.09; y += 0.01) {
      for (double z = 0.0; z <= 0.06; z += 0.01) {
        const Eigen::Vector3d p(x, y, z);
        const double b = box_distance(p);
        if (b < 0.015 || b > 0.03) continue;
        double d = std::numeric_limits<double>::infinity();
        for (Eigen::Index i = 0; i < seen.size(); ++i)
          d = std::min(d, (seen.points.col(i).cast<double>() - p).norm());
        free_space.push_back({p, d});
      }
    }
  }
  ASSERT_GT(free_space.size(), 300u);
  const Model without = Gpis().Fit(seen);
  const Model with = Gpis().Fit(seen, {}, free_space);
  // The first fit contradicts some of them; those (at most free_space_rows) became value rows −s·min(margin,
  // d).
  const Gpis::Options o;
  const int added = with.report().free_space_points;
  EXPECT_GT(added, 20);
  EXPECT_LE(added, o.free_space_rows);
  EXPECT_EQ(with.report().rows, without.report().rows + added);
  const double s = with.report().gradient_slope;
  const auto nv = with.value_targets().size();
  for (Eigen::Index row = nv - added; row < nv; ++row) {
    const Eigen::Vector3d p = with.value_sites().col(row);
    const auto it =
        std::find_if(free_space.begin(), free_space.end(), [&](const auto& f) { return f.point == p; });
    ASSERT_NE(it, free_space.end());
    EXPECT_DOUBLE_EQ(with.value_targets()(row), -s * std::min(o.free_space_margin_m, it->distance_m));
    EXPECT_GT(without.Mean(p), -s * o.free_space_margin_m);  // only contradicted candidates are used
  }
  // Along rays from the centre toward the hidden faces (+x, ±y), the estimate's surface comes closer to the
  // box; toward the seen top it stays.
  Rng rng(8);
  double hidden_without = 0.0, hidden_with = 0.0, top_with = 0.0;
  int hidden = 0, top = 0;
  for (int i = 0; i < 300; ++i) {
    Eigen::Vector3d u = rng.UnitVector();
    u.z() *= 0.2;
    u.normalize();
    // The true surface along u: the box's ray exit distance.
    const Eigen::Vector3d t = (half.array() / u.array().abs().max(1e-9)).matrix();
    const double truth = t.minCoeff();
    if (u.x() > 0.3 || std::abs(u.y()) > 0.6) {
      hidden_without += std::abs(ZeroRadius(without, centre, u) - truth);
      hidden_with += std::abs(ZeroRadius(with, centre, u) - truth);
      ++hidden;
    }
  }
  for (int i = 0; i < 50; ++i) {
    Eigen::Vector3d u(rng.Uniform(-0.3, 0.3), rng.Uniform(-0.3, 0.3), 1.0);
    u.normalize();
    const double truth = (half.array() / u.array().abs().max(1e-9)).minCoeff();
    top_with += std::abs(ZeroRadius(with, centre, u) - truth);
    ++top;
  }
  hidden_without /= hidden;
  hidden_with /= hidden;
  top_with /= top;
  std::cout << "[ info ] " << added << " free-space rows; hidden side error " << hidden_without * 1000
            << " mm without, " << hidden_with * 1000 << " mm with; seen top " << top_with * 1000 << " mm\n";
  EXPECT_LT(hidden_with, 0.7 * hidden_without);
  EXPECT_LT(top_with, 0.003);
  ExpectThrowWith<InvalidArgument>(
      [&] {
        Gpis().Fit(seen, {}, {{Eigen::Vector3d(std::nan(""), 0, 0), 0.01}});
      },
      {"free-space point 0", "non-finite"});
}

TEST(Gpis, TooManyObservationRowsAreRefusedBeforeAnythingIsFactorized) {
  // 1001 points with normals are 4004 rows: over the 4000 a fit takes (a 20 000-row contacts file once ran to
  // 6.6 GB). That 990 points still fit is checked in tests/slow/ (a 3986-row factorization).
  ExpectThrowWith<InvalidArgument>(
      [] { Gpis().Fit(SpherePoints(1001, 0.05, Eigen::Vector3d::Zero(), false)); },
      {"4030 observation rows", "1001 visual points", "more than the 4000"});
  Gpis::Options o;
  o.outside_points = 1000000000;
  ExpectThrowWith<InvalidArgument>([&] { Gpis{o}; }, {"outside_points = 1000000000", "[0, 1000]"});
}

TEST(Gpis, BadInputGivesClearErrors) {
  ExpectThrowWith<InvalidArgument>([] { Gpis().Fit(PointCloud{}); }, {"no observation"});
  PointCloud same;
  same.points = Eigen::Matrix3Xf::Ones(3, 10);
  ExpectThrowWith<InvalidArgument>([&] { Gpis().Fit(same); }, {"all 10 observations", "0.1 mm"});
  PointCloud nan_normal = SpherePoints(10, 0.05, Eigen::Vector3d::Zero(), false);
  nan_normal.normals(1, 4) = std::nanf("");
  ExpectThrowWith<InvalidArgument>([&] { Gpis().Fit(nan_normal); }, {"visual point 4", "normal"});
  Gpis::Options o;
  o.outside_radius_factor = 0.5;
  ExpectThrowWith<InvalidArgument>([&] { Gpis{o}; }, {"outside_radius_factor = 0.5", "must be > 1"});
  o = {};
  o.thin_plate_radius_m = 0.1;
  ExpectThrowWith<InvalidArgument>(
      [&] { Gpis(o).Fit(SpherePoints(10, 0.05, Eigen::Vector3d::Zero(), false)); },
      {"thin_plate_radius_m = 0.1", "served diameter"});
}

TEST(Gpis, DuplicateObservationsAreMerged) {
  PointCloud cloud = SpherePoints(20, 0.05, Eigen::Vector3d::Zero(), false);
  PointCloud twice = cloud;
  twice.points.conservativeResize(3, 40);
  twice.normals.conservativeResize(3, 40);
  twice.points.rightCols(20) = cloud.points;
  twice.normals.rightCols(20) = cloud.normals;
  const Model model = Gpis().Fit(twice);
  EXPECT_EQ(model.report().merged, 20);
  EXPECT_EQ(model.report().visual_points, 20);
  const Model once = Gpis().Fit(cloud);
  EXPECT_NEAR(model.Mean(Eigen::Vector3d(0.01, 0.02, 0)), once.Mean(Eigen::Vector3d(0.01, 0.02, 0)), 1e-12);
}

}  // namespace
}  // namespace vhgrasp::gpis

namespace vhgrasp::gpis {
namespace {

TEST(Gpis, LogMarginalLikelihoodMatchesTheDenseFormula) {
  const PointCloud cloud = SpherePoints(30, 0.05, Eigen::Vector3d::Zero(), true);
  for (KernelType type : kAllKernels) {
    const Model model = Gpis(Gpis::Options{.kernel = type}).Fit(cloud);
    const Eigen::MatrixXd K = model.Covariance();
    const Eigen::VectorXd& y = model.residual();
    // log det from an LU factorization (the determinant itself under- or overflows at this size).
    const double log_det = K.partialPivLu().matrixLU().diagonal().array().abs().log().sum();
    const double dense = -0.5 * y.dot(K.inverse() * y) - 0.5 * log_det -
                         0.5 * static_cast<double>(y.size()) * std::log(2 * std::numbers::pi);
    EXPECT_NEAR(model.report().log_marginal_likelihood, dense, 1e-6 * std::abs(dense)) << ToString(type);
  }
}

TEST(Gpis, HyperparameterFitRaisesTheLikelihoodWithinBounds) {
  const PointCloud cloud = SpherePoints(60, 0.05, Eigen::Vector3d::Zero(), true);
  for (KernelType type : kAllKernels) {
    Gpis::Options o;
    o.kernel = type;
    const Model fixed = Gpis(o).Fit(cloud);
    o.fit_hyperparameters = true;
    const Model fitted = Gpis(o).Fit(cloud);
    const FitReport& r = fitted.report();
    EXPECT_GT(r.hyperparameter_evaluations, 3) << ToString(type);
    EXPECT_GE(r.log_marginal_likelihood, fixed.report().log_marginal_likelihood - 1e-9) << ToString(type);
    EXPECT_GE(r.noise_scale, 0.1 - 1e-9);
    EXPECT_LE(r.noise_scale, 10.0 + 1e-9);
    if (type != KernelType::kThinPlate) {
      EXPECT_GE(r.kernel_length_m, 0.1 * fitted.object_radius_m() - 1e-9);
      EXPECT_LE(r.kernel_length_m, 4.0 * fitted.object_radius_m() + 1e-9);
    } else {
      EXPECT_EQ(r.kernel_length_m, fixed.report().kernel_length_m);  // R stays the served diameter
    }
    std::cout << "[ info ] " << ToString(type) << ": log ML " << fixed.report().log_marginal_likelihood
              << " -> " << r.log_marginal_likelihood << " in " << r.hyperparameter_evaluations
              << " evaluations\n";
    // Deterministic.
    EXPECT_EQ(Gpis(o).Fit(cloud).report().log_marginal_likelihood, r.log_marginal_likelihood);
  }
}

}  // namespace
}  // namespace vhgrasp::gpis
