#include "vhgrasp/perception/symmetry.hpp"

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/sampling.hpp"

namespace vhgrasp::perception {
namespace {

/// Per cone of directions from the sensor, the nearest range the sensor saw: a dense grid over the window
/// of directions the object and its mirror images can take.
class ZBuffer {
 public:
  ZBuffer(const Eigen::Vector3d& sensor, const Eigen::Vector3d& axis, double cone_rad,
          const Eigen::Vector3d& window_lo, const Eigen::Vector3d& window_hi)
      : sensor_(sensor), axis_(axis), ax_(axis.unitOrthogonal()), ay_(axis.cross(ax_)), cone_(cone_rad) {
    double u_lo = std::numeric_limits<double>::infinity(), u_hi = -u_lo, v_lo = u_lo, v_hi = -u_lo;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d c((k & 1) ? window_hi.x() : window_lo.x(),
                              (k & 2) ? window_hi.y() : window_lo.y(),
                              (k & 4) ? window_hi.z() : window_lo.z());
      const Eigen::Vector3d d = c - sensor_;
      const double z = std::max(d.dot(axis_), 1e-3);
      u_lo = std::min(u_lo, d.dot(ax_) / z);
      u_hi = std::max(u_hi, d.dot(ax_) / z);
      v_lo = std::min(v_lo, d.dot(ay_) / z);
      v_hi = std::max(v_hi, d.dot(ay_) / z);
    }
    // A window seen from very close is wide: the cells grow so that the grid stays bounded.
    constexpr double kMaxCells = 1500.0;
    cone_ = std::max({cone_, (u_hi - u_lo) / kMaxCells, (v_hi - v_lo) / kMaxCells});
    u0_ = u_lo;
    v0_ = v_lo;
    nu_ = static_cast<int>(std::ceil((u_hi - u_lo) / cone_)) + 1;
    nv_ = static_cast<int>(std::ceil((v_hi - v_lo) / cone_)) + 1;
    range_.assign(static_cast<std::size_t>(nu_) * static_cast<std::size_t>(nv_),
                  std::numeric_limits<float>::infinity());
  }

  void Add(const Eigen::Vector3d& p) {
    if (const auto c = Cell(p)) {
      float& r = range_[*c];
      r = std::min(r, static_cast<float>((p - sensor_).norm()));
    }
  }

  /// Every cell takes the nearest range of its 3 × 3 neighbourhood: a mirror image a little beyond the
  /// object's silhouette is not taken for free space by one cell of discretization.
  void Dilate() {
    std::vector<float> out = range_;
    for (int v = 0; v < nv_; ++v)
      for (int u = 0; u < nu_; ++u) {
        float r = out[static_cast<std::size_t>(v) * nu_ + u];
        for (int dv = -1; dv <= 1; ++dv)
          for (int du = -1; du <= 1; ++du) {
            const int uu = u + du, vv = v + dv;
            if (uu >= 0 && uu < nu_ && vv >= 0 && vv < nv_)
              r = std::min(r, range_[static_cast<std::size_t>(vv) * nu_ + uu]);
          }
        out[static_cast<std::size_t>(v) * nu_ + u] = r;
      }
    range_ = std::move(out);
  }

  /// Whether the sensor saw past p by more than tolerance (unknown directions: no).
  bool SeenThrough(const Eigen::Vector3d& p, double tolerance) const {
    const auto c = Cell(p);
    return c && static_cast<double>(range_[*c]) > (p - sensor_).norm() + tolerance;
  }

 private:
  std::optional<std::size_t> Cell(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - sensor_;
    const double z = d.dot(axis_);
    if (!(z > 1e-6)) return std::nullopt;
    const double fu = std::floor((d.dot(ax_) / z - u0_) / cone_);
    const double fv = std::floor((d.dot(ay_) / z - v0_) / cone_);
    if (!(fu >= 0.0 && fu < nu_ && fv >= 0.0 && fv < nv_)) return std::nullopt;
    return static_cast<std::size_t>(fv) * static_cast<std::size_t>(nu_) + static_cast<std::size_t>(fu);
  }

  Eigen::Vector3d sensor_, axis_, ax_, ay_;
  double cone_;
  double u0_ = 0.0, v0_ = 0.0;
  int nu_ = 0, nv_ = 0;
  std::vector<float> range_;
};

}  // namespace

void SymmetryOptions::Validate() const {
  const auto positive = [](const char* name, double v) {
    if (!(v > 0.0 && std::isfinite(v))) {
      throw InvalidArgument(std::string("SymmetryOptions::") + name + " = " + FormatValue(v) +
                            "; must be finite and > 0");
    }
  };
  positive("offset_step_m", offset_step_m);
  positive("cone_rad", cone_rad);
  if (!(angle_step_deg > 0.0 && angle_step_deg <= 90.0)) {
    throw InvalidArgument("SymmetryOptions::angle_step_deg = " + FormatValue(angle_step_deg) +
                          "; must be in (0, 90]");
  }
  if (!(violation_tolerance_m >= 0.0 && std::isfinite(violation_tolerance_m))) {
    throw InvalidArgument("SymmetryOptions::violation_tolerance_m = " + FormatValue(violation_tolerance_m) +
                          "; must be finite and >= 0");
  }
  if (!(max_violation_fraction >= 0.0 && max_violation_fraction <= 1.0)) {
    throw InvalidArgument("SymmetryOptions::max_violation_fraction = " + FormatValue(max_violation_fraction) +
                          "; must be in [0, 1]");
  }
  if (!(min_new_distance_m >= 0.0 && std::isfinite(min_new_distance_m))) {
    throw InvalidArgument("SymmetryOptions::min_new_distance_m = " + FormatValue(min_new_distance_m) +
                          "; must be finite and >= 0");
  }
  positive("crossing_band_m", crossing_band_m);
  if (!(max_crossing_misalignment >= 0.0 && max_crossing_misalignment <= 1.0)) {
    throw InvalidArgument("SymmetryOptions::max_crossing_misalignment = " +
                          FormatValue(max_crossing_misalignment) + "; must be in [0, 1]");
  }
  if (min_crossing_points < 1) {
    throw InvalidArgument("SymmetryOptions::min_crossing_points = " + std::to_string(min_crossing_points) +
                          "; must be >= 1");
  }
  if (probes < 10)
    throw InvalidArgument("SymmetryOptions::probes = " + std::to_string(probes) + "; must be >= 10");
  if (max_points < 0 || max_points > 1000) {
    throw InvalidArgument("SymmetryOptions::max_points = " + std::to_string(max_points) +
                          "; must be in [0, 1000]");
  }
}

SymmetryCompletion CompleteBySymmetry(const PointCloud& object_W, const PointCloud& reduced_W,
                                      const Eigen::Matrix3Xf& scene_W, const Eigen::Vector3d& sensor_W,
                                      const SymmetryOptions& o) {
  o.Validate();
  SymmetryCompletion out;
  if (object_W.size() < 10 || reduced_W.empty() || o.max_points == 0) {
    out.note = "symmetry: not tried (" + std::to_string(object_W.size()) + " object points)";
    return out;
  }
  const Eigen::Matrix3Xd object = object_W.points.cast<double>();
  const Eigen::Vector3d lo = object.rowwise().minCoeff();
  const Eigen::Vector3d hi = object.rowwise().maxCoeff();
  const double reach = 2.0 * std::max(hi.x() - lo.x(), hi.y() - lo.y()) + 0.1;
  const Eigen::Vector3d centroid = object.rowwise().mean();
  ZBuffer zbuffer(sensor_W, (centroid - sensor_W).normalized(), o.cone_rad,
                  Eigen::Vector3d(lo.x() - reach, lo.y() - reach, std::min(0.0, lo.z())),
                  Eigen::Vector3d(hi.x() + reach, hi.y() + reach, hi.z()));
  for (Eigen::Index i = 0; i < scene_W.cols(); ++i) {
    const Eigen::Vector3f p = scene_W.col(i);
    if (p.allFinite()) zbuffer.Add(p.cast<double>());
  }
  zbuffer.Dilate();
  // The probes: an even stride of the object's points, with their normals.
  const Eigen::Index n_all = object.cols();
  const Eigen::Index n_probes = std::min<Eigen::Index>(n_all, o.probes);
  Eigen::Matrix3Xd probes(3, n_probes), probe_normals = Eigen::Matrix3Xd::Zero(3, n_probes);
  for (Eigen::Index k = 0; k < n_probes; ++k) {
    probes.col(k) = object.col(k * n_all / n_probes);
    if (object_W.has_normals())
      probe_normals.col(k) = object_W.normals.col(k * n_all / n_probes).cast<double>();
  }
  const auto violated = [&](const Eigen::Vector3d& q) {
    return q.z() < -o.violation_tolerance_m || zbuffer.SeenThrough(q, o.violation_tolerance_m);
  };
  const int slack = std::max(2, static_cast<int>(std::ceil(0.01 * static_cast<double>(n_probes))));
  const double band = std::max(o.crossing_band_m, 2.0 * o.offset_step_m);
  // The best offset of the plane with the given azimuth.
  const auto best_plane = [&](double azimuth_rad) {
    MirrorPlane plane;
    plane.normal_W = Eigen::Vector3d(std::cos(azimuth_rad), std::sin(azimuth_rad), 0.0);
    if (plane.normal_W.x() < -1e-12 || (std::abs(plane.normal_W.x()) <= 1e-12 && plane.normal_W.y() < 0.0))
      plane.normal_W = -plane.normal_W;  // away from the sensor (W's x points away from it)
    const Eigen::VectorXd t = plane.normal_W.transpose() * probes;
    const Eigen::VectorXd cos_n = (plane.normal_W.transpose() * probe_normals).cwiseAbs().transpose();
    struct Offset {
      double s;
      int violations;
      int crossing;
      double misalignment;
    };
    std::vector<Offset> scan;
    int fewest = std::numeric_limits<int>::max();
    const double t_min = t.minCoeff(), t_max = t.maxCoeff();
    for (double s = t_min; s <= t_max; s += o.offset_step_m) {
      Offset f{s, 0, 0, 0.0};
      for (Eigen::Index k = 0; k < n_probes; ++k) {
        const Eigen::Vector3d q = probes.col(k) + 2.0 * (s - t(k)) * plane.normal_W;
        f.violations += violated(q) ? 1 : 0;
        if (std::abs(t(k) - s) < band) {
          ++f.crossing;
          f.misalignment += cos_n(k);
        }
      }
      if (f.crossing > 0) f.misalignment /= f.crossing;
      scan.push_back(f);
      fewest = std::min(fewest, f.violations);
    }
    // Of the offsets within the slack of the fewest violations that the seen surface crosses, those where it
    // crosses the plane most nearly at right angles (within 0.02 of the least mean |cos|), and of those the
    // middle one: a mirror-symmetric surface is smooth across its plane, so its normals there lie in the
    // plane (a plane in front of a ball's centre makes no violation, but its crossing normals point to the
    // sensor); where that holds over a range (a box's top crosses every plane at right angles), the range's
    // middle, between the offsets the seen faces' mirror images pin from both sides.
    std::vector<const Offset*> feasible;
    double least = std::numeric_limits<double>::infinity();
    for (const Offset& f : scan) {
      if (f.violations > fewest + slack || f.crossing < o.min_crossing_points) continue;
      feasible.push_back(&f);
      least = std::min(least, f.misalignment);
    }
    std::vector<const Offset*> best_crossing;
    for (const Offset* f : feasible)
      if (f->misalignment <= least + 0.02) best_crossing.push_back(f);
    const Offset* chosen = best_crossing.empty() ? nullptr : best_crossing[best_crossing.size() / 2];
    if (!chosen) return plane;  // no seen surface crosses it: no evidence for the offset
    plane.crossed = true;
    plane.offset_m = chosen->s;
    plane.violation_fraction = static_cast<double>(chosen->violations) / static_cast<double>(n_probes);
    plane.crossing_misalignment = chosen->misalignment;
    plane.accepted = plane.violation_fraction <= o.max_violation_fraction &&
                     plane.crossing_misalignment <= o.max_crossing_misalignment;
    return plane;
  };
  const auto score = [](const MirrorPlane& p) {
    return p.violation_fraction + 0.1 * p.crossing_misalignment;
  };
  const double step = o.angle_step_deg * std::numbers::pi / 180.0;
  MirrorPlane best;
  double best_azimuth = 0.0;
  for (double a = 0.0; a < std::numbers::pi - 1e-9; a += step) {
    MirrorPlane p = best_plane(a);
    if (score(p) < score(best)) {
      best = p;
      best_azimuth = a;
    }
  }
  out.planes = {best, best_plane(best_azimuth + 0.5 * std::numbers::pi)};

  // The completion: the reduced observations mirrored about every accepted plane, and about both.
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->resize(static_cast<std::size_t>(n_all));
  for (Eigen::Index i = 0; i < n_all; ++i)
    (*cloud)[static_cast<std::size_t>(i)].getVector3fMap() = object_W.points.col(i);
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(cloud);
  pcl::Indices nn(1);
  std::vector<float> nn_d2(1);
  std::vector<Eigen::Vector3f> points, normals;
  const auto keep = [&](const Eigen::Vector3d& q, const Eigen::Vector3d& n) {
    if (violated(q) || q.z() < 0.0) return;
    const pcl::PointXYZ pq(static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z()));
    if (tree.radiusSearch(pq, o.min_new_distance_m, nn, nn_d2, 1) > 0) return;
    points.push_back(q.cast<float>());
    normals.push_back(n.cast<float>());
  };
  std::vector<const MirrorPlane*> used;
  for (const MirrorPlane& p : out.planes)
    if (p.accepted) used.push_back(&p);
  for (Eigen::Index i = 0; i < reduced_W.size(); ++i) {
    const Eigen::Vector3d p = reduced_W.points.col(i).cast<double>();
    const Eigen::Vector3d n = reduced_W.has_normals()
                                  ? Eigen::Vector3d(reduced_W.normals.col(i).cast<double>())
                                  : Eigen::Vector3d::Zero();
    for (const MirrorPlane* m : used) keep(m->Mirror(p), m->MirrorDirection(n));
    if (used.size() == 2)
      keep(used[1]->Mirror(used[0]->Mirror(p)), used[1]->MirrorDirection(used[0]->MirrorDirection(n)));
  }
  std::ostringstream note;
  note << "symmetry:";
  for (const MirrorPlane& p : out.planes) {
    const double azimuth = std::atan2(p.normal_W.y(), p.normal_W.x()) * 180.0 / std::numbers::pi;
    note << " plane at " << FormatFixed(azimuth, 0) << "° ";
    if (!p.crossed) {
      note << "(not used: no offset within the seen surface's span is crossed by enough of its points);";
      continue;
    }
    note << "offset " << FormatFixed(p.offset_m * 1000.0, 1) << " mm, "
         << FormatFixed(100.0 * p.violation_fraction, 1) << " % seen through, crossing normals "
         << FormatFixed(std::acos(std::min(1.0, p.crossing_misalignment)) * 180.0 / std::numbers::pi, 0)
         << "° to it (" << (p.accepted ? "used" : "not used") << ");";
  }
  if (!points.empty()) {
    Eigen::Matrix3Xf pts(3, static_cast<Eigen::Index>(points.size()));
    Eigen::Matrix3Xf nrm(3, static_cast<Eigen::Index>(points.size()));
    for (std::size_t i = 0; i < points.size(); ++i) {
      pts.col(static_cast<Eigen::Index>(i)) = points[i];
      nrm.col(static_cast<Eigen::Index>(i)) = normals[i];
    }
    PointCloud all;
    all.points = pts;
    if (reduced_W.has_normals()) all.normals = nrm;
    out.points_W = all.Select(FarthestPointSample(pts, o.max_points));
  }
  note << " " << out.points_W.size() << " completion points";
  out.note = note.str();
  return out;
}

}  // namespace vhgrasp::perception
