#pragma once
/// \file
/// Contact wrenches of a grasp: linearized friction cones mapped into the 6-D wrench space (design §5 "Grasp
/// quality"; Ferrari & Canny 1992).

#include <Eigen/Core>
#include <vector>

#include "vhgrasp/core/contact.hpp"
#include "vhgrasp/core/friction.hpp"
#include "vhgrasp/core/triangle_mesh.hpp"

namespace vhgrasp::quality {

/// The m unit edges −n + μ(cos θ_k t₁ + sin θ_k t₂), θ_k = 2πk/m, normalized, of the friction cone at a
/// contact with outward unit normal n (columns). The cone points into the object: a finger pushes along −n.
/// Its half-angle is atan μ toward an edge and atan(μ cos(π/m)) toward the middle of a face.
Eigen::Matrix3Xd FrictionConeEdges(const Eigen::Vector3d& outward_normal, double mu, int edges);

/// λ = 1 / (largest distance of the mesh's vertices from o): makes torques comparable with forces (design
/// §5).
double TorqueScale(const TriangleMesh& mesh, const Eigen::Vector3d& o);

/// The wrenches [f; λ (c − o) × f] of every cone edge f of every contact c (columns, 6 × (m·contacts), plus
/// two torsional wrenches [−n; λ((c − o) × (−n) ± γ n)] per contact for soft fingers). Throws InvalidArgument
/// when a contact has no normal or λ is not positive.
Eigen::Matrix<double, 6, Eigen::Dynamic> ContactWrenches(const std::vector<Contact>& contacts,
                                                         const Eigen::Vector3d& o, double lambda,
                                                         const FrictionModel& friction);

}  // namespace vhgrasp::quality
