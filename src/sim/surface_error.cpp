#include "vhgrasp/sim/surface_error.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/random.hpp"
#include "vhgrasp/meshing/collision_mesh.hpp"

namespace vhgrasp::sim {

SurfaceSamples SampleSurface(const TriangleMesh& mesh, int count, std::uint64_t seed) {
  mesh.Validate();
  if (count < 0) throw InvalidArgument("SampleSurface: count = " + std::to_string(count) + "; must be >= 0");
  const Eigen::Index F = mesh.num_faces();
  std::vector<double> cumulative(static_cast<std::size_t>(F));
  double total = 0.0;
  for (Eigen::Index f = 0; f < F; ++f) {
    const Eigen::Vector3d a = mesh.vertices.col(mesh.faces(0, f)).cast<double>();
    const Eigen::Vector3d b = mesh.vertices.col(mesh.faces(1, f)).cast<double>();
    const Eigen::Vector3d c = mesh.vertices.col(mesh.faces(2, f)).cast<double>();
    total += 0.5 * (b - a).cross(c - a).norm();
    cumulative[static_cast<std::size_t>(f)] = total;
  }
  if (!(total > 0.0)) throw InvalidArgument("SampleSurface: the mesh has no area");
  Rng rng(seed, 0);
  SurfaceSamples s;
  s.points.resize(3, count);
  s.normals.resize(3, count);
  for (int i = 0; i < count; ++i) {
    const double pick = rng.Uniform() * total;
    const auto f = static_cast<Eigen::Index>(std::min<std::ptrdiff_t>(
        std::lower_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin(), F - 1));
    const Eigen::Vector3d a = mesh.vertices.col(mesh.faces(0, f)).cast<double>();
    const Eigen::Vector3d b = mesh.vertices.col(mesh.faces(1, f)).cast<double>();
    const Eigen::Vector3d c = mesh.vertices.col(mesh.faces(2, f)).cast<double>();
    double u = rng.Uniform(), v = rng.Uniform();
    if (u + v > 1.0) {
      u = 1.0 - u;
      v = 1.0 - v;
    }
    s.points.col(i) = a + u * (b - a) + v * (c - a);
    s.normals.col(i) = (b - a).cross(c - a).normalized();
  }
  return s;
}

DistanceStats DistanceToMesh(const Eigen::Matrix3Xd& points, const TriangleMesh& mesh) {
  DistanceStats d;
  d.count = static_cast<int>(points.cols());
  if (d.count == 0) return d;
  const meshing::CollisionMesh target(mesh);
  double sum = 0.0, sum2 = 0.0;
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    const double e = target.PointDistance(points.col(i)).distance_m;
    sum += e;
    sum2 += e * e;
    d.max_m = std::max(d.max_m, e);
  }
  d.mean_m = sum / d.count;
  d.rms_m = std::sqrt(sum2 / d.count);
  return d;
}

}  // namespace vhgrasp::sim
