#pragma once
// Closed, outward-facing test meshes built in code (known areas, volumes and normals).

#include <cmath>
#include <numbers>

#include <algorithm>
#include <functional>

#include "vhgrasp/core/triangle_mesh.hpp"
#include "vhgrasp/meshing/decimate.hpp"
#include "vhgrasp/meshing/marching_cubes.hpp"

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

/// Signed distance-like insideness (f > 0 inside, design §2) of a few solids, for meshing like a GPIS.
using Insideness = std::function<double(const Eigen::Vector3d&)>;

/// A box with rounded edges (radius r), side lengths size, centred at c.
inline Insideness RoundedBox(const Eigen::Vector3d& size, double r, const Eigen::Vector3d& c) {
  return [=](const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = (p - c).cwiseAbs() - (0.5 * size - Eigen::Vector3d::Constant(r));
    const double outside = q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
    return r - outside;
  };
}

/// A capped cylinder of radius r and height h standing on z = base along +z, axis through (x, y).
inline Insideness UprightCylinder(double r, double h, double x = 0.0, double y = 0.0, double base = 0.0) {
  return [=](const Eigen::Vector3d& p) {
    const double radial = r - std::hypot(p.x() - x, p.y() - y);
    const double vertical = 0.5 * h - std::abs(p.z() - (base + 0.5 * h));
    return radial < 0.0 && vertical < 0.0 ? -std::hypot(radial, vertical) : std::min(radial, vertical);
  };
}

/// A mug-like solid: an upright cylinder (radius r, height h, on z = 0) with a ring handle on its +x side.
inline Insideness MugLike(double r, double h) {
  const Insideness body = UprightCylinder(r, h);
  return [=](const Eigen::Vector3d& p) {
    // Torus in the x-z plane: centre (r + 0.02, 0, h/2), ring radius 0.03, tube radius 0.008.
    const Eigen::Vector3d d = p - Eigen::Vector3d(r + 0.015, 0.0, 0.5 * h);
    const double ring = std::hypot(std::hypot(d.x(), d.z()) - 0.03, d.y());
    return std::max(body(p), 0.008 - ring);
  };
}

/// Marching cubes of an insideness function over box (resolution res), seeded at seed: closed and
/// 2-manifold like the estimated meshes the planners see.
inline TriangleMesh MeshOf(const Insideness& f, const Eigen::AlignedBox3d& box, const Eigen::Matrix3Xd& seed,
                           double res = 0.004) {
  meshing::MarchingCubes::Options o;
  o.resolution_m = res;
  const meshing::MarchingCubes mc(o);
  const meshing::BatchField field = [&](const Eigen::Matrix3Xd& points, Eigen::VectorXd& values) {
    values.resize(points.cols());
    for (Eigen::Index i = 0; i < points.cols(); ++i) values(i) = f(points.col(i));
  };
  return mc.Run(field, box, seed).mesh;
}

/// Two separate 5 cm cubes, 20 cm apart along x, in one mesh: two components.
inline TriangleMesh TwoBoxes() {
  TriangleMesh two = BoxMesh({0.05, 0.05, 0.05});
  const TriangleMesh other = BoxMesh({0.05, 0.05, 0.05}, {0.2, 0, 0});
  two.vertices.conservativeResize(3, 16);
  two.vertices.rightCols(8) = other.vertices;
  two.faces.conservativeResize(3, 24);
  two.faces.rightCols(12) = other.faces.array() + 8;
  return two;
}

/// A one-column seed matrix for MeshOf.
inline Eigen::Matrix3Xd SeedAt(double x, double y, double z) {
  Eigen::Matrix3Xd s(3, 1);
  s << x, y, z;
  return s;
}

/// The estimated-mesh stand-ins, resting on the table z = 0: closed marching-cubes meshes of solids,
/// decimated as the pipeline does for planning.
inline TriangleMesh Can() {  // 3.5 cm radius, 14 cm tall
  return meshing::Decimate(
      MeshOf(UprightCylinder(0.035, 0.14),
             Eigen::AlignedBox3d(Eigen::Vector3d(-0.06, -0.06, -0.03), Eigen::Vector3d(0.06, 0.06, 0.17)),
             SeedAt(0.035, 0, 0.07), 0.005),
      3000);
}
inline TriangleMesh Box() {  // 6 × 8 × 12 cm
  return meshing::Decimate(
      MeshOf(RoundedBox(Eigen::Vector3d(0.06, 0.08, 0.12), 0.005, {0, 0, 0.06}),
             Eigen::AlignedBox3d(Eigen::Vector3d(-0.06, -0.07, -0.03), Eigen::Vector3d(0.06, 0.07, 0.15)),
             SeedAt(0.03, 0, 0.06), 0.005),
      3000);
}
inline TriangleMesh Mug() {  // 3.5 cm radius, 10 cm tall, a ring handle
  return meshing::Decimate(
      MeshOf(MugLike(0.035, 0.10),
             Eigen::AlignedBox3d(Eigen::Vector3d(-0.06, -0.06, -0.03), Eigen::Vector3d(0.12, 0.06, 0.13)),
             SeedAt(0.035, 0, 0.05), 0.004),
      3000);
}

}  // namespace vhgrasp::testing
