#include "vhgrasp/sim/primitive_scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/random.hpp"

namespace vhgrasp::sim {
namespace {

constexpr double kNoHit = -1.0;

/// Slab test against the box [-h, h]; returns the entry distance (or exit when starting inside), kNoHit if
/// none.
double RayBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& h) {
  double t0 = -std::numeric_limits<double>::infinity();
  double t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-15) {
      if (std::abs(o[a]) > h[a]) return kNoHit;
      continue;
    }
    double ta = (-h[a] - o[a]) / d[a];
    double tb = (h[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (t0 > t1 || t1 <= 0.0) return kNoHit;
  return t0 > 0.0 ? t0 : t1;
}

double RayCylinder(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double r, double half_height) {
  double best = std::numeric_limits<double>::infinity();
  // Side: (ox + t dx)² + (oy + t dy)² = r².
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a > 1e-15) {
    const double b = 2.0 * (o.x() * d.x() + o.y() * d.y());
    const double c = o.x() * o.x() + o.y() * o.y() - r * r;
    const double disc = b * b - 4.0 * a * c;
    if (disc >= 0.0) {
      const double s = std::sqrt(disc);
      for (double t : {(-b - s) / (2.0 * a), (-b + s) / (2.0 * a)}) {
        if (t > 0.0 && std::abs(o.z() + t * d.z()) <= half_height) best = std::min(best, t);
      }
    }
  }
  // Caps.
  if (std::abs(d.z()) > 1e-15) {
    for (double z : {-half_height, half_height}) {
      const double t = (z - o.z()) / d.z();
      const Eigen::Vector3d p = o + t * d;
      if (t > 0.0 && p.x() * p.x() + p.y() * p.y() <= r * r) best = std::min(best, t);
    }
  }
  return std::isfinite(best) ? best : kNoHit;
}

double RayRectangle(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double hx, double hy) {
  if (std::abs(d.z()) < 1e-15) return kNoHit;
  const double t = -o.z() / d.z();
  const Eigen::Vector3d p = o + t * d;
  return (t > 0.0 && std::abs(p.x()) <= hx && std::abs(p.y()) <= hy) ? t : kNoHit;
}

}  // namespace

void PrimitiveScene::RenderOptions::Validate() const {
  camera.Validate();
  if (!(depth_noise_m >= 0.0)) {
    throw InvalidArgument("RenderOptions::depth_noise_m = " + FormatValue(depth_noise_m) + "; must be >= 0");
  }
  if (!(outlier_fraction >= 0.0 && outlier_fraction <= 1.0)) {
    throw InvalidArgument("RenderOptions::outlier_fraction = " + FormatValue(outlier_fraction) +
                          "; must be in [0, 1]");
  }
  // The camera must see the scene from within its range (an inf position would render nothing, quietly).
  for (const auto& [name, p] :
       {std::pair{"camera_position_S", camera_position_S}, std::pair{"look_at_S", look_at_S}}) {
    if (!p.allFinite() || p.norm() > 100.0) {
      throw InvalidArgument(std::string("RenderOptions::") + name + " = (" + FormatValue(p.x()) + ", " +
                            FormatValue(p.y()) + ", " + FormatValue(p.z()) +
                            "); must be finite and within 100 m of the scene's origin");
    }
  }
}

void PrimitiveScene::AddBox(const Eigen::Isometry3d& pose_S, const Eigen::Vector3d& size_m) {
  if (!(size_m.array() > 0.0).all()) throw InvalidArgument("PrimitiveScene::AddBox: sides must be > 0");
  primitives_.push_back({Kind::kBox, pose_S, size_m});
}

void PrimitiveScene::AddCylinder(const Eigen::Isometry3d& pose_S, double radius_m, double height_m) {
  if (!(radius_m > 0.0) || !(height_m > 0.0)) {
    throw InvalidArgument("PrimitiveScene::AddCylinder: radius and height must be > 0");
  }
  primitives_.push_back({Kind::kCylinder, pose_S, Eigen::Vector3d(radius_m, radius_m, height_m)});
}

void PrimitiveScene::AddRectangle(const Eigen::Isometry3d& pose_S, double size_x_m, double size_y_m) {
  if (!(size_x_m > 0.0) || !(size_y_m > 0.0))
    throw InvalidArgument("PrimitiveScene::AddRectangle: sides must be > 0");
  primitives_.push_back({Kind::kRectangle, pose_S, Eigen::Vector3d(size_x_m, size_y_m, 0.0)});
}

double PrimitiveScene::Intersect(const Eigen::Vector3d& origin_S, const Eigen::Vector3d& direction_S) const {
  double best = std::numeric_limits<double>::infinity();
  for (const Primitive& p : primitives_) {
    const Eigen::Isometry3d inv = p.pose_S.inverse();
    const Eigen::Vector3d o = inv * origin_S;
    const Eigen::Vector3d d = inv.linear() * direction_S;
    double t = kNoHit;
    switch (p.kind) {
      case Kind::kBox:
        t = RayBox(o, d, 0.5 * p.size_m);
        break;
      case Kind::kCylinder:
        t = RayCylinder(o, d, p.size_m.x(), 0.5 * p.size_m.z());
        break;
      case Kind::kRectangle:
        t = RayRectangle(o, d, 0.5 * p.size_m.x(), 0.5 * p.size_m.y());
        break;
    }
    if (t > 0.0) best = std::min(best, t);
  }
  return std::isfinite(best) ? best : kNoHit;
}

RenderedScene PrimitiveScene::Render(const RenderOptions& options) const {
  options.Validate();
  const PinholeCamera& cam = options.camera;
  RenderedScene out;
  out.T_SC = LookAt(options.camera_position_S, options.look_at_S);
  const Eigen::Matrix3d R = out.T_SC.linear();
  Rng rng(options.seed);
  std::vector<Eigen::Vector3f> points;
  points.reserve(static_cast<std::size_t>(cam.width) * static_cast<std::size_t>(cam.height));
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      // Ray through the pixel with unit optical-axis component, so t is the depth z.
      const Eigen::Vector3d ray_C((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
      const double t = Intersect(options.camera_position_S, R * ray_C);
      if (t < cam.min_range_m || t > cam.max_range_m) continue;
      double depth = t;
      if (options.outlier_fraction > 0.0 && rng.Uniform() < options.outlier_fraction) {
        depth = rng.Uniform(cam.min_range_m, t + 0.3);
        ++out.outliers;
      } else if (options.depth_noise_m > 0.0) {
        depth += rng.Normal(0.0, options.depth_noise_m);
      }
      points.push_back((ray_C * depth).cast<float>());
    }
  }
  out.cloud_C.points.resize(3, static_cast<Eigen::Index>(points.size()));
  for (std::size_t i = 0; i < points.size(); ++i)
    out.cloud_C.points.col(static_cast<Eigen::Index>(i)) = points[i];
  return out;
}

PrimitiveScene PrimitiveScene::TableTop() {
  PrimitiveScene scene;
  const auto at = [](double x, double y, double z, double yaw_rad = 0.0) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(x, y, z);
    return T;
  };
  scene.AddRectangle(at(0.2, 0.0, 0.0), 1.6, 1.2);    // table top
  scene.AddRectangle(at(0.5, 0.0, -0.75), 4.0, 4.0);  // floor
  Eigen::Isometry3d wall = at(1.4, 0.0, 0.5);
  wall.linear() = Eigen::AngleAxisd(EIGEN_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  scene.AddRectangle(wall, 3.0, 4.0);
  scene.AddBox(at(0.0, -0.10, 0.06), Eigen::Vector3d(0.06, 0.08, 0.12));
  scene.AddCylinder(at(0.02, 0.12, 0.055), 0.035, 0.11);
  return scene;
}

}  // namespace vhgrasp::sim
