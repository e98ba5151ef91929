#pragma once
/// \file
/// How far an estimated surface is from the true one: seeded surface samples and exact point–mesh distances.

#include <Eigen/Core>
#include <cstdint>

#include "vhgrasp/core/triangle_mesh.hpp"

namespace vhgrasp::sim {

/// Points spread uniformly over a mesh's area, with the outward normals of their faces.
struct SurfaceSamples {
  Eigen::Matrix3Xd points;
  Eigen::Matrix3Xd normals;
};
/// count points, uniform by area, from the seed. Throws InvalidArgument for a mesh without area.
SurfaceSamples SampleSurface(const TriangleMesh& mesh, int count, std::uint64_t seed);

struct DistanceStats {
  int count = 0;
  double mean_m = 0.0;
  double rms_m = 0.0;
  double max_m = 0.0;
};
/// Exact distances from each point to the nearest point of mesh (FCL). An empty point set gives count 0.
DistanceStats DistanceToMesh(const Eigen::Matrix3Xd& points, const TriangleMesh& mesh);

}  // namespace vhgrasp::sim
