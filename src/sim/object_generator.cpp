#include "vhgrasp/sim/object_generator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>

#include "core/parallel.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/random.hpp"
#include "vhgrasp/meshing/decimate.hpp"
#include "vhgrasp/meshing/marching_cubes.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"

namespace vhgrasp::sim {
namespace {

using Vec3 = Eigen::Vector3d;
/// A signed distance: < 0 inside, > 0 outside [m].
using Sdf = std::function<double(const Vec3&)>;

constexpr std::pair<ObjectKind, std::string_view> kNames[] = {
    {ObjectKind::kBox, "box"},
    {ObjectKind::kFlatBox, "flat_box"},
    {ObjectKind::kCylinder, "cylinder"},
    {ObjectKind::kSphere, "sphere"},
    {ObjectKind::kEllipsoid, "ellipsoid"},
    {ObjectKind::kSuperquadric, "superquadric"},
    {ObjectKind::kBottle, "bottle"},
    {ObjectKind::kMug, "mug"},
    {ObjectKind::kSprayBottle, "spray_bottle"},
    {ObjectKind::kDrill, "drill"},
};

// Exact distances of primitives centred at the origin (Quílez, "distance functions").
double SdBox(const Vec3& p, const Vec3& half) {
  const Vec3 q = p.cwiseAbs() - half;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}
double SdRoundBox(const Vec3& p, const Vec3& half, double radius) {
  return SdBox(p, half - Vec3::Constant(radius)) - radius;
}
/// A cylinder along z, |z| ≤ half_height.
double SdCylinder(const Vec3& p, double radius, double half_height) {
  const double dx = std::hypot(p.x(), p.y()) - radius;
  const double dz = std::abs(p.z()) - half_height;
  return std::min(std::max(dx, dz), 0.0) + std::hypot(std::max(dx, 0.0), std::max(dz, 0.0));
}
/// A cone frustum along z from radius r_bottom at z = −h to r_top at z = +h.
double SdCappedCone(const Vec3& p, double h, double r_bottom, double r_top) {
  const Eigen::Vector2d q(std::hypot(p.x(), p.y()), p.z());
  const Eigen::Vector2d k1(r_top, h);
  const Eigen::Vector2d k2(r_top - r_bottom, 2.0 * h);
  const Eigen::Vector2d ca(q.x() - std::min(q.x(), q.y() < 0.0 ? r_bottom : r_top), std::abs(q.y()) - h);
  const Eigen::Vector2d cb = q - k1 + k2 * std::clamp((k1 - q).dot(k2) / k2.squaredNorm(), 0.0, 1.0);
  const double s = (cb.x() < 0.0 && ca.y() < 0.0) ? -1.0 : 1.0;
  return s * std::sqrt(std::min(ca.squaredNorm(), cb.squaredNorm()));
}
/// A ring in the xz plane: major radius R about the y axis, tube radius r.
double SdTorusXZ(const Vec3& p, double R, double r) {
  return std::hypot(std::hypot(p.x(), p.z()) - R, p.y()) - r;
}
/// Quílez's bound for an ellipsoid (exact on the surface, a good distance near it).
double SdEllipsoid(const Vec3& p, const Vec3& radii) {
  const double k0 = p.cwiseQuotient(radii).norm();
  const double k1 = p.cwiseQuotient(radii.cwiseProduct(radii)).norm();
  return k1 > 0.0 ? k0 * (k0 - 1.0) / k1 : -radii.minCoeff();
}
/// Barr's superellipsoid inside-outside function turned into a distance-like field (exact sign, ~distance
/// near the surface).
double SdSuperquadric(const Vec3& p, const Vec3& radii, double e1, double e2) {
  const double x = std::pow(std::abs(p.x() / radii.x()), 2.0 / e2);
  const double y = std::pow(std::abs(p.y() / radii.y()), 2.0 / e2);
  const double z = std::pow(std::abs(p.z() / radii.z()), 2.0 / e1);
  const double F = std::pow(x + y, e2 / e1) + z;
  return (std::pow(F, e1 / 2.0) - 1.0) * radii.minCoeff();
}

Sdf Moved(Sdf f, const Vec3& centre) {
  return [f = std::move(f), centre](const Vec3& p) { return f(p - centre); };
}
Sdf Union(std::vector<Sdf> parts) {
  return [parts = std::move(parts)](const Vec3& p) {
    double d = std::numeric_limits<double>::infinity();
    for (const Sdf& f : parts) d = std::min(d, f(p));
    return d;
  };
}
Sdf Minus(Sdf a, Sdf b) {
  return [a = std::move(a), b = std::move(b)](const Vec3& p) { return std::max(a(p), -b(p)); };
}

struct Shape {
  Sdf sdf;
  Eigen::AlignedBox3d box;  ///< encloses the shape
  double finest_m = 1.0;    ///< the thinnest feature (a wall, a handle) the grid must resolve
  std::vector<std::pair<std::string, double>> dimensions_m;
};

Shape MakeShape(ObjectKind kind, Rng& rng) {
  Shape s;
  auto dim = [&](const char* name, double lo, double hi) {
    const double v = rng.Uniform(lo, hi);
    s.dimensions_m.emplace_back(name, v);
    return v;
  };
  auto box_around = [&](const Vec3& lo, const Vec3& hi) { s.box = Eigen::AlignedBox3d(lo, hi); };
  switch (kind) {
    case ObjectKind::kBox:
    case ObjectKind::kFlatBox: {
      const bool flat = kind == ObjectKind::kFlatBox;
      s.finest_m = 0.02;
      const double x = flat ? dim("size_x", 0.02, 0.05) : dim("size_x", 0.03, 0.09);
      const double y = flat ? dim("size_y", 0.10, 0.22) : dim("size_y", 0.04, 0.20);
      const double z = flat ? dim("size_z", 0.12, 0.25) : dim("size_z", 0.04, 0.20);
      const double r = dim("edge_radius", 0.001, 0.003);
      const Vec3 half(x / 2, y / 2, z / 2);
      s.sdf = [half, r](const Vec3& p) { return SdRoundBox(p - Vec3(0, 0, half.z()), half, r); };
      box_around(Vec3(-half.x(), -half.y(), 0), Vec3(half.x(), half.y(), z));
      break;
    }
    case ObjectKind::kCylinder: {
      const double r = dim("radius", 0.02, 0.05);
      const double h = dim("height", 0.05, 0.22);
      s.sdf = [r, h](const Vec3& p) { return SdCylinder(p - Vec3(0, 0, h / 2), r, h / 2); };
      box_around(Vec3(-r, -r, 0), Vec3(r, r, h));
      break;
    }
    case ObjectKind::kSphere: {
      const double r = dim("radius", 0.025, 0.06);
      s.sdf = [r](const Vec3& p) { return (p - Vec3(0, 0, r)).norm() - r; };
      box_around(Vec3(-r, -r, 0), Vec3(r, r, 2 * r));
      break;
    }
    case ObjectKind::kEllipsoid: {
      const double a = dim("radius_x", 0.03, 0.09);
      const double b = dim("radius_y", 0.025, std::min(a, 0.07));
      const double c = dim("radius_z", 0.02, 0.06);
      const Vec3 radii(a, b, c);
      s.sdf = [radii](const Vec3& p) { return SdEllipsoid(p - Vec3(0, 0, radii.z()), radii); };
      box_around(Vec3(-a, -b, 0), Vec3(a, b, 2 * c));
      break;
    }
    case ObjectKind::kSuperquadric: {
      const Vec3 radii(dim("radius_x", 0.025, 0.07), dim("radius_y", 0.025, 0.07),
                       dim("radius_z", 0.025, 0.07));
      const double e1 = dim("exponent_1", 0.3, 1.4);
      const double e2 = dim("exponent_2", 0.3, 1.4);
      s.sdf = [radii, e1, e2](const Vec3& p) {
        return SdSuperquadric(p - Vec3(0, 0, radii.z()), radii, e1, e2);
      };
      box_around(Vec3(-radii.x(), -radii.y(), 0), Vec3(radii.x(), radii.y(), 2 * radii.z()));
      break;
    }
    case ObjectKind::kBottle: {
      const double R = dim("body_radius", 0.025, 0.045);
      const double body_h = dim("body_height", 0.09, 0.16);
      const double shoulder_h = dim("shoulder_height", 0.6 * R, 1.2 * R);
      const double neck_r = dim("neck_radius", 0.35 * R, 0.5 * R);
      const double neck_h = dim("neck_height", 0.02, 0.04);
      const double cap_h = 0.015;
      s.finest_m = 2 * neck_r;
      const double cap_r = neck_r + 0.002;
      const double top = body_h + shoulder_h + neck_h + cap_h;
      s.sdf =
          Union({Moved([=](const Vec3& p) { return SdCylinder(p, R, body_h / 2); }, Vec3(0, 0, body_h / 2)),
                 Moved([=](const Vec3& p) { return SdCappedCone(p, shoulder_h / 2, R, neck_r); },
                       Vec3(0, 0, body_h + shoulder_h / 2)),
                 Moved([=](const Vec3& p) { return SdCylinder(p, neck_r, neck_h / 2 + 0.002); },
                       Vec3(0, 0, body_h + shoulder_h + neck_h / 2)),
                 Moved([=](const Vec3& p) { return SdCylinder(p, cap_r, cap_h / 2); },
                       Vec3(0, 0, top - cap_h / 2))});
      box_around(Vec3(-R, -R, 0), Vec3(R, R, top));
      break;
    }
    case ObjectKind::kMug: {
      const double R = dim("outer_radius", 0.035, 0.05);
      const double h = dim("height", 0.07, 0.11);
      const double wall = dim("wall", 0.005, 0.007);
      const double bottom = 0.007;
      const double handle_R = dim("handle_radius", 0.25 * h, 0.33 * h);
      const double handle_r = dim("handle_thickness", 0.005, 0.008);
      s.finest_m = std::min(wall, 2 * handle_r);
      const Sdf outside =
          Union({Moved([=](const Vec3& p) { return SdCylinder(p, R, h / 2); }, Vec3(0, 0, h / 2)),
                 Moved([=](const Vec3& p) { return SdTorusXZ(p, handle_R, handle_r); }, Vec3(R, 0, h / 2))});
      // The cavity reaches above the rim so that the mug is open at the top.
      const Sdf cavity =
          Moved([=](const Vec3& p) { return SdCylinder(p, R - wall, h / 2); }, Vec3(0, 0, bottom + h / 2));
      s.sdf = Minus(outside, cavity);
      box_around(Vec3(-R, -R, 0), Vec3(R + handle_R + handle_r, R, h));
      break;
    }
    case ObjectKind::kSprayBottle: {
      const double w = dim("body_width", 0.06, 0.09);
      const double d = dim("body_depth", 0.035, 0.05);
      const double h = dim("body_height", 0.11, 0.15);
      const double neck_r = dim("neck_radius", 0.012, 0.016);
      const double neck_h = 0.02;
      const double head_l = dim("head_length", 0.06, 0.08);
      const double head_h = dim("head_height", 0.03, 0.04);
      const double head_w = 0.03;
      const double trigger_h = dim("trigger_length", 0.025, 0.035);
      s.finest_m = 0.01;  // the trigger
      const double corner = std::min(0.015, d / 2 - 0.002);
      const double head_z = h + neck_h + head_h / 2;
      const double head_x = head_l / 2 - 0.02;  // the head juts forward (+x) over the body
      s.sdf = Union(
          {Moved([=](const Vec3& p) { return SdRoundBox(p, Vec3(w / 2, d / 2, h / 2), corner); },
                 Vec3(0, 0, h / 2)),
           Moved([=](const Vec3& p) { return SdCylinder(p, neck_r, neck_h / 2 + 0.003); },
                 Vec3(0, 0, h + neck_h / 2)),
           Moved(
               [=](const Vec3& p) { return SdRoundBox(p, Vec3(head_l / 2, head_w / 2, head_h / 2), 0.004); },
               Vec3(head_x, 0, head_z)),
           Moved([=](const Vec3& p) { return SdCylinder(Vec3(p.z(), p.y(), p.x()), 0.006, 0.008); },
                 Vec3(head_x + head_l / 2 + 0.006, 0, head_z + head_h / 4)),
           Moved(
               [=](const Vec3& p) { return SdRoundBox(p, Vec3(0.005, 0.008, trigger_h / 2 + 0.003), 0.002); },
               Vec3(head_x + head_l / 2 - 0.012, 0, head_z - head_h / 2 - trigger_h / 2))});
      box_around(Vec3(-w / 2, -d / 2, 0),
                 Vec3(std::max(w / 2, head_x + head_l / 2 + 0.014), d / 2, head_z + head_h / 2));
      break;
    }
    case ObjectKind::kDrill: {
      const double grip_r = dim("grip_radius", 0.018, 0.024);
      const double grip_h = dim("grip_height", 0.08, 0.11);
      const Vec3 battery(dim("battery_length", 0.07, 0.09), dim("battery_width", 0.06, 0.075),
                         dim("battery_height", 0.03, 0.045));
      const double barrel_r = dim("barrel_radius", 0.026, 0.034);
      const double barrel_l = dim("barrel_length", 0.14, 0.18);
      const double chuck_l = 0.035;
      s.finest_m = 0.024;  // the chuck
      const double chuck_r = 0.012;
      const double grip_z = battery.z() + grip_h / 2;
      const double barrel_z = battery.z() + grip_h + barrel_r * 0.7;
      const double barrel_x = barrel_l / 2 - 0.05;  // the grip sits under the barrel's rear
      s.sdf = Union(
          {Moved([=](const Vec3& p) { return SdRoundBox(p, battery / 2, 0.005); },
                 Vec3(0, 0, battery.z() / 2)),
           Moved([=](const Vec3& p) { return SdCylinder(p, grip_r, grip_h / 2 + 0.005); },
                 Vec3(0, 0, grip_z)),
           Moved([=](const Vec3& p) { return SdCylinder(Vec3(p.z(), p.y(), p.x()), barrel_r, barrel_l / 2); },
                 Vec3(barrel_x, 0, barrel_z)),
           Moved(
               [=](const Vec3& p) {
                 return SdCylinder(Vec3(p.z(), p.y(), p.x()), chuck_r, chuck_l / 2 + 0.003);
               },
               Vec3(barrel_x + barrel_l / 2 + chuck_l / 2, 0, barrel_z))});
      const double front = barrel_x + barrel_l / 2 + chuck_l + 0.003;
      box_around(
          Vec3(std::min(-battery.x() / 2, barrel_x - barrel_l / 2), -std::max(battery.y() / 2, barrel_r), 0),
          Vec3(std::max(battery.x() / 2, front), std::max(battery.y() / 2, barrel_r), barrel_z + barrel_r));
      break;
    }
  }
  return s;
}

}  // namespace

std::string_view ToString(ObjectKind kind) {
  for (const auto& [k, name] : kNames) {
    if (k == kind) return name;
  }
  return "?";
}

ObjectKind ParseObjectKind(std::string_view text) {
  std::string all;
  for (const auto& [k, name] : kNames) {
    if (name == text) return k;
    all += (all.empty() ? "" : ", ") + std::string(name);
  }
  throw InvalidArgument("object kind '" + std::string(text) + "': expected one of " + all);
}

std::vector<ObjectKind> AllObjectKinds() {
  std::vector<ObjectKind> kinds;
  for (const auto& [k, name] : kNames) kinds.push_back(k);
  return kinds;
}

void ObjectGenerator::Options::Validate() const {
  if (!(resolution_m >= 0.0) || resolution_m > 0.02) {
    throw InvalidArgument("ObjectGenerator::Options::resolution_m = " + FormatValue(resolution_m) +
                          "; must be in [0, 0.02] (0: automatic)");
  }
  if (max_faces < 100) {
    throw InvalidArgument("ObjectGenerator::Options::max_faces = " + std::to_string(max_faces) +
                          "; must be >= 100");
  }
}

ObjectGenerator::ObjectGenerator() : ObjectGenerator(Options{}) {}
ObjectGenerator::ObjectGenerator(Options options) : options_(std::move(options)) {
  options_.Validate();
  if (options_.kinds.empty()) options_.kinds = AllObjectKinds();
}

GeneratedObject ObjectGenerator::Generate(std::uint64_t seed, int index) const {
  Rng rng(seed, static_cast<std::uint64_t>(index));
  const auto pick = rng.UniformInt(0, static_cast<std::int64_t>(options_.kinds.size()) - 1);
  return Generate(seed, index, options_.kinds[static_cast<std::size_t>(pick)]);
}

GeneratedObject ObjectGenerator::Generate(std::uint64_t seed, int index, ObjectKind kind) const {
  if (index < 0)
    throw InvalidArgument("ObjectGenerator::Generate: index = " + std::to_string(index) + "; must be >= 0");
  // The dimensions come from their own stream, so forcing the kind does not change them.
  Rng rng(seed ^ 0x9E3779B97F4A7C15ULL, static_cast<std::uint64_t>(index));
  Shape shape = MakeShape(kind, rng);
  const double largest = shape.box.sizes().maxCoeff();
  const double res = options_.resolution_m > 0.0
                         ? options_.resolution_m
                         // Fine enough for the thinnest part, coarse enough that decimating stays cheap.
                         : std::clamp(std::min(largest / 25.0, shape.finest_m / 2.5), 0.0015, 0.005);
  meshing::MarchingCubes::Options mc;
  mc.resolution_m = res;
  mc.track_surface = false;
  mc.keep_largest_component = true;
  const Sdf& sdf = shape.sdf;
  const meshing::BatchField field = [&sdf](const Eigen::Matrix3Xd& points, Eigen::VectorXd& values) {
    values.resize(points.cols());
    for (Eigen::Index i = 0; i < points.cols(); ++i) values[i] = -sdf(points.col(i));
  };
  Eigen::AlignedBox3d box = shape.box;
  box.min() -= Eigen::Vector3d::Constant(3.0 * res);
  box.max() += Eigen::Vector3d::Constant(3.0 * res);
  const meshing::MeshingResult meshed = meshing::MarchingCubes(mc).Run(field, box, Eigen::Matrix3Xd());
  GeneratedObject out;
  out.kind = kind;
  out.index = index;
  char name[64];
  std::snprintf(name, sizeof name, "%s_%03d", std::string(ToString(kind)).c_str(), index);
  out.name = name;
  out.dimensions_m = std::move(shape.dimensions_m);
  out.mesh = meshing::Decimate(meshed.mesh, options_.max_faces);
  if (!meshing::IsWatertight(out.mesh)) {
    throw Error("ObjectGenerator: " + out.name + " (seed " + std::to_string(seed) +
                ") did not come out watertight at resolution " + FormatValue(res) + " m");
  }
  return out;
}

std::vector<GeneratedObject> ObjectGenerator::GenerateMany(int first, int count, std::uint64_t seed,
                                                           const ThreadPool* pool) const {
  if (count < 0 || first < 0) {
    throw InvalidArgument("ObjectGenerator::GenerateMany: first = " + std::to_string(first) +
                          ", count = " + std::to_string(count) + "; both must be >= 0");
  }
  std::vector<GeneratedObject> out(static_cast<std::size_t>(count));
  detail::ParallelFor(pool, count, [&](int, long long i) {
    out[static_cast<std::size_t>(i)] = Generate(seed, first + static_cast<int>(i));
  });
  return out;
}

}  // namespace vhgrasp::sim
