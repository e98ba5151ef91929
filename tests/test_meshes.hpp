#pragma once
// Closed, outward-facing test meshes built in code (known areas, volumes and normals).

#include <cmath>
#include <numbers>

#include "vhgrasp/core/triangle_mesh.hpp"

namespace vhgrasp::testing {

/// An axis-aligned box with the given side lengths centred at c: 8 vertices, 12 faces, counter-clockwise seen
/// from outside (corner k = x + 2y + 4z).
inline TriangleMesh BoxMesh(const Eigen::Vector3d& size, const Eigen::Vector3d& c = Eigen::Vector3d::Zero()) {
  TriangleMesh m;
  m.vertices.resize(3, 8);
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d unit((k & 1), (k >> 1) & 1, (k >> 2) & 1);
    m.vertices.col(k) = (c + (unit - Eigen::Vector3d::Constant(0.5)).cwiseProduct(size)).cast<float>();
  }
  m.faces.resize(3, 12);
  m.faces << 0, 0, 4, 4, 0, 0, 2, 2, 0, 0, 1, 1,  //
      2, 3, 5, 7, 1, 5, 7, 6, 4, 6, 3, 7,         //
      3, 1, 7, 6, 5, 4, 3, 7, 6, 2, 7, 5;
  return m;
}

/// A closed cylinder along x of radius r and length len centred at c, n segments around.
inline TriangleMesh CylinderMeshX(double r, double len, const Eigen::Vector3d& c, int n = 64) {
  TriangleMesh m;
  m.vertices.resize(3, 2 * n + 2);
  for (int i = 0; i < n; ++i) {
    const double a = 2 * std::numbers::pi * i / n;
    for (int e = 0; e < 2; ++e) {
      m.vertices.col(2 * i + e) =
          (c + Eigen::Vector3d((e ? 0.5 : -0.5) * len, r * std::cos(a), r * std::sin(a))).cast<float>();
    }
  }
  m.vertices.col(2 * n) = (c - Eigen::Vector3d(0.5 * len, 0, 0)).cast<float>();
  m.vertices.col(2 * n + 1) = (c + Eigen::Vector3d(0.5 * len, 0, 0)).cast<float>();
  m.faces.resize(3, 4 * n);
  for (int i = 0; i < n; ++i) {
    const int a0 = 2 * i, a1 = 2 * i + 1, b0 = 2 * ((i + 1) % n), b1 = 2 * ((i + 1) % n) + 1;
    m.faces.col(4 * i) << a0, b0, b1;  // side
    m.faces.col(4 * i + 1) << a0, b1, a1;
    m.faces.col(4 * i + 2) << 2 * n, b0, a0;      // cap at −x
    m.faces.col(4 * i + 3) << 2 * n + 1, a1, b1;  // cap at +x
  }
  return m;
}

}  // namespace vhgrasp::testing
