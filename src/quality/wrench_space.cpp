#include "vhgrasp/quality/wrench_space.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <string>

#include "vhgrasp/core/error.hpp"

namespace vhgrasp::quality {

Eigen::Matrix3Xd FrictionConeEdges(const Eigen::Vector3d& outward_normal, double mu, int edges) {
  const Eigen::Vector3d n = outward_normal.normalized();
  const Eigen::Vector3d t1 = n.unitOrthogonal();
  const Eigen::Vector3d t2 = n.cross(t1);
  Eigen::Matrix3Xd cone(3, edges);
  for (int k = 0; k < edges; ++k) {
    const double theta = 2.0 * std::numbers::pi * k / edges;
    // The rim sits at distance μ from the axis at unit depth: half-angle atan μ at every edge.
    cone.col(k) = (-n + mu * (std::cos(theta) * t1 + std::sin(theta) * t2)).normalized();
  }
  return cone;
}

double TorqueScale(const TriangleMesh& mesh, const Eigen::Vector3d& o) {
  if (mesh.num_vertices() == 0) throw InvalidArgument("TorqueScale: the mesh has no vertex");
  const double r = (mesh.vertices.cast<double>().colwise() - o).colwise().norm().maxCoeff();
  if (!(r > 0.0)) throw InvalidArgument("TorqueScale: every vertex lies at o");
  return 1.0 / r;
}

Eigen::Matrix<double, 6, Eigen::Dynamic> ContactWrenches(const std::vector<Contact>& contacts,
                                                         const Eigen::Vector3d& o, double lambda,
                                                         const FrictionModel& friction) {
  friction.Validate();
  if (!(lambda > 0.0) || !std::isfinite(lambda)) {
    throw InvalidArgument("ContactWrenches: lambda = " + FormatValue(lambda) + "; must be > 0");
  }
  const bool soft = friction.model == ContactModel::kSoftFinger && friction.torsion_m > 0.0;
  const int per_contact = friction.cone_edges + (soft ? 2 : 0);
  Eigen::Matrix<double, 6, Eigen::Dynamic> w(6, per_contact * static_cast<Eigen::Index>(contacts.size()));
  Eigen::Index col = 0;
  for (std::size_t i = 0; i < contacts.size(); ++i) {
    const Contact& c = contacts[i];
    if (!c.normal || !(c.normal->norm() > 0.5)) {
      throw InvalidArgument("ContactWrenches: contact " + std::to_string(i) +
                            " has no outward normal; force closure needs it");
    }
    const Eigen::Vector3d arm = c.point - o;
    const Eigen::Matrix3Xd cone = FrictionConeEdges(*c.normal, friction.mu, friction.cone_edges);
    for (Eigen::Index k = 0; k < cone.cols(); ++k, ++col) {
      w.col(col) << cone.col(k), lambda * arm.cross(cone.col(k));
    }
    if (soft) {
      const Eigen::Vector3d n = c.normal->normalized();
      for (double sign : {1.0, -1.0}) {
        w.col(col++) << -n, lambda * (arm.cross(-n) + sign * friction.torsion_m * n);
      }
    }
  }
  return w;
}

}  // namespace vhgrasp::quality
