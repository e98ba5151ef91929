#include "vhgrasp/sim/depth_camera.hpp"

#include <embree3/rtcore.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "core/parallel.hpp"
#include "vhgrasp/core/error.hpp"

namespace vhgrasp::sim {
namespace {

/// Owns an Embree device and scene.
struct EmbreeScene {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~EmbreeScene() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

void ThrowOnEmbreeError(RTCDevice device, const char* what) {
  const RTCError e = rtcGetDeviceError(device);
  if (e != RTC_ERROR_NONE)
    throw Error(std::string("DepthCamera: Embree failed to ") + what + " (error " + std::to_string(e) + ")");
}

}  // namespace

std::string_view ToString(DepthNoiseModel model) {
  return model == DepthNoiseModel::kNone ? "none" : "nguyen2012";
}

DepthNoiseModel ParseDepthNoiseModel(std::string_view text) {
  if (text == "none") return DepthNoiseModel::kNone;
  if (text == "nguyen2012") return DepthNoiseModel::kNguyen2012;
  throw InvalidArgument("depth noise model '" + std::string(text) + "': expected none or nguyen2012");
}

void DepthCamera::Options::Validate() const {
  camera.Validate();
  if (!(baseline_m > 0.0)) {
    throw InvalidArgument("DepthCamera::Options::baseline_m = " + FormatValue(baseline_m) + "; must be > 0");
  }
  if (!(disparity_step_px > 0.0)) {
    throw InvalidArgument("DepthCamera::Options::disparity_step_px = " + FormatValue(disparity_step_px) +
                          "; must be > 0");
  }
  if (!(grazing_dropout_deg > 0.0)) {
    throw InvalidArgument("DepthCamera::Options::grazing_dropout_deg = " + FormatValue(grazing_dropout_deg) +
                          "; must be > 0 (>= 90: no dropout)");
  }
}

DepthCamera::DepthCamera() : DepthCamera(Options{}) {}
DepthCamera::DepthCamera(Options options) : options_(options) { options_.Validate(); }

double DepthCamera::AxialSigma(double depth_m, double incidence_rad) const {
  if (options_.noise == DepthNoiseModel::kNone) return 0.0;
  const double dz = depth_m - 0.4;
  double sigma = 0.0012 + 0.0019 * dz * dz;
  const double limit = 60.0 * M_PI / 180.0;
  if (incidence_rad > limit) {
    const double theta = std::min(incidence_rad, M_PI / 2 - 1e-3);
    const double g = M_PI / 2 - theta;
    sigma += 0.0001 / std::sqrt(depth_m) * theta * theta / (g * g);
  }
  return sigma;
}

double DepthCamera::LateralSigmaPx(double incidence_rad) const {
  if (options_.noise == DepthNoiseModel::kNone) return 0.0;
  const double theta = std::min(incidence_rad, M_PI / 2 - 1e-3);
  return 0.8 + 0.035 * theta / (M_PI / 2 - theta);
}

double DepthCamera::Quantize(double depth_m) const {
  if (!options_.quantize || !(depth_m > 0.0)) return depth_m;
  const double fb = options_.camera.fx * options_.baseline_m;
  const double step = options_.disparity_step_px;
  const double disparity = std::round(fb / depth_m / step) * step;
  return disparity > 0.0 ? fb / disparity : std::numeric_limits<double>::infinity();
}

DepthFrame DepthCamera::Render(const std::vector<TriangleMesh>& meshes_W, const Eigen::Isometry3d& T_WC,
                               std::uint64_t seed, const ThreadPool* pool) const {
  const PinholeCamera& cam = options_.camera;
  DepthFrame frame;
  const auto start = std::chrono::steady_clock::now();
  EmbreeScene es;
  es.device = rtcNewDevice("threads=1");
  if (!es.device) throw Error("DepthCamera: Embree could not create a device");
  es.scene = rtcNewScene(es.device);
  for (std::size_t m = 0; m < meshes_W.size(); ++m) {
    const TriangleMesh& mesh = meshes_W[m];
    mesh.Validate();
    if (!mesh.vertices.allFinite()) {
      throw InvalidArgument("DepthCamera::Render: mesh " + std::to_string(m) + " has non-finite vertices");
    }
    if (mesh.num_faces() == 0) continue;
    RTCGeometry geom = rtcNewGeometry(es.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), mesh.num_vertices()));
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), mesh.num_faces()));
    ThrowOnEmbreeError(es.device, "allocate a geometry");
    for (Eigen::Index i = 0; i < mesh.num_vertices(); ++i) {
      for (int k = 0; k < 3; ++k) vb[3 * i + k] = mesh.vertices(k, i);
    }
    for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
      for (int k = 0; k < 3; ++k) ib[3 * f + k] = static_cast<unsigned>(mesh.faces(k, f));
    }
    rtcCommitGeometry(geom);
    rtcAttachGeometryByID(es.scene, geom, static_cast<unsigned>(m));
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(es.scene);
  ThrowOnEmbreeError(es.device, "build the scene");

  struct Row {
    std::vector<Eigen::Vector3f> points;
    std::vector<int> mesh;
    std::size_t grazing = 0, out_of_range = 0;
  };
  std::vector<Row> rows(static_cast<std::size_t>(cam.height));
  frame.depth_m = Eigen::MatrixXf::Zero(cam.height, cam.width);
  const Eigen::Matrix3d R = T_WC.linear();
  const Eigen::Vector3d origin = T_WC.translation();
  const double max_incidence = options_.grazing_dropout_deg * M_PI / 180.0;
  detail::ParallelFor(pool, cam.height, [&](int, long long v) {
    Row& row = rows[static_cast<std::size_t>(v)];
    Rng rng(seed, static_cast<std::uint64_t>(v));
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    for (int u = 0; u < cam.width; ++u) {
      const Eigen::Vector3d d_C((u - cam.cx) / cam.fx, (static_cast<double>(v) - cam.cy) / cam.fy, 1.0);
      const Eigen::Vector3d d_W = R * d_C.normalized();
      RTCRayHit rh;
      rh.ray.org_x = static_cast<float>(origin.x());
      rh.ray.org_y = static_cast<float>(origin.y());
      rh.ray.org_z = static_cast<float>(origin.z());
      rh.ray.dir_x = static_cast<float>(d_W.x());
      rh.ray.dir_y = static_cast<float>(d_W.y());
      rh.ray.dir_z = static_cast<float>(d_W.z());
      rh.ray.tnear = 0.0f;
      rh.ray.tfar = std::numeric_limits<float>::infinity();
      rh.ray.mask = 0xFFFFFFFFu;
      rh.ray.flags = 0;
      rh.ray.time = 0.0f;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(es.scene, &context, &rh);
      if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
      const Eigen::Vector3d n(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
      const double cos_incidence = std::abs(n.normalized().dot(d_W));
      const double incidence = std::acos(std::min(1.0, cos_incidence));
      if (incidence > max_incidence) {
        ++row.grazing;
        continue;
      }
      const double depth = static_cast<double>(rh.ray.tfar) / d_C.norm();  // along the optical axis
      double measured = depth;
      double du = 0.0, dv = 0.0;
      if (options_.noise != DepthNoiseModel::kNone) {
        measured += rng.Normal(0.0, AxialSigma(depth, incidence));
        const double lateral = LateralSigmaPx(incidence);
        du = rng.Normal(0.0, lateral);
        dv = rng.Normal(0.0, lateral);
      }
      measured = Quantize(measured);
      if (!(measured >= cam.min_range_m && measured <= cam.max_range_m)) {
        ++row.out_of_range;
        continue;
      }
      const Eigen::Vector3d p((u + du - cam.cx) / cam.fx * measured, (v + dv - cam.cy) / cam.fy * measured,
                              measured);
      row.points.push_back(p.cast<float>());
      row.mesh.push_back(static_cast<int>(rh.hit.geomID));
      frame.depth_m(v, u) = static_cast<float>(measured);
    }
  });
  std::size_t total = 0;
  for (const Row& r : rows) total += r.points.size();
  frame.cloud_C.points.resize(3, static_cast<Eigen::Index>(total));
  frame.mesh_index.reserve(total);
  Eigen::Index k = 0;
  for (const Row& r : rows) {
    for (std::size_t i = 0; i < r.points.size(); ++i) frame.cloud_C.points.col(k++) = r.points[i];
    frame.mesh_index.insert(frame.mesh_index.end(), r.mesh.begin(), r.mesh.end());
    frame.dropped_grazing += r.grazing;
    frame.out_of_range += r.out_of_range;
  }
  frame.render_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return frame;
}

void CameraPlacement::Validate() const {
  if (!(distance_min_m > 0.0) || !(distance_max_m >= distance_min_m) || !(distance_max_m <= kMaxDistanceM)) {
    throw InvalidArgument(
        "CameraPlacement: need 0 < distance_min_m <= distance_max_m <= " + FormatValue(kMaxDistanceM) +
        " m; got " + FormatValue(distance_min_m) + ", " + FormatValue(distance_max_m));
  }
  if (!(elevation_min_deg > 0.0) || !(elevation_max_deg >= elevation_min_deg) ||
      !(elevation_max_deg < 90.0)) {
    throw InvalidArgument("CameraPlacement: need 0 < elevation_min_deg <= elevation_max_deg < 90; got " +
                          FormatValue(elevation_min_deg) + ", " + FormatValue(elevation_max_deg));
  }
  if (!(azimuth_range_deg >= 0.0) || azimuth_range_deg > 180.0) {
    throw InvalidArgument("CameraPlacement::azimuth_range_deg = " + FormatValue(azimuth_range_deg) +
                          "; must be in [0, 180]");
  }
}

Eigen::Isometry3d CameraPlacement::Sample(const Eigen::Vector3d& target_S, Rng& rng) const {
  Validate();
  const auto draw = [&](double lo, double hi) { return lo == hi ? lo : rng.Uniform(lo, hi); };
  const double distance = draw(distance_min_m, distance_max_m);
  const double elevation = draw(elevation_min_deg, elevation_max_deg) * M_PI / 180.0;
  const double azimuth =
      azimuth_range_deg > 0.0 ? rng.Uniform(-azimuth_range_deg, azimuth_range_deg) * M_PI / 180.0 : 0.0;
  const Eigen::Vector3d position =
      target_S + distance * Eigen::Vector3d(-std::cos(elevation) * std::cos(azimuth),
                                            -std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
  return LookAt(position, target_S);
}

TriangleMesh TableTopMesh(double size_x_m, double size_y_m) {
  if (!(size_x_m > 0.0) || !(size_y_m > 0.0)) {
    throw InvalidArgument("TableTopMesh: sides must be > 0; got " + FormatValue(size_x_m) + ", " +
                          FormatValue(size_y_m));
  }
  const float hx = static_cast<float>(size_x_m / 2), hy = static_cast<float>(size_y_m / 2);
  return TriangleMesh::FromLists({{-hx, -hy, 0}, {hx, -hy, 0}, {hx, hy, 0}, {-hx, hy, 0}},
                                 {{0, 1, 2}, {0, 2, 3}});
}

}  // namespace vhgrasp::sim
