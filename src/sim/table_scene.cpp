#include "vhgrasp/sim/table_scene.hpp"

#include <LinearMath/btConvexHullComputer.h>
#include <btBulletDynamicsCommon.h>

#include <cmath>
#include <memory>
#include <sstream>
#include <vector>

#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/random.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"

namespace vhgrasp::sim {

void TableScene::Options::Validate() const {
  const auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw InvalidArgument(std::string("TableScene::Options::") + name + " = " + FormatValue(v) +
                            "; must be > 0");
    }
  };
  positive(scale_min, "scale_min");
  positive(scale_max, "scale_max");
  if (scale_max < scale_min) {
    throw InvalidArgument("TableScene::Options: scale_max = " + FormatValue(scale_max) +
                          " < scale_min = " + FormatValue(scale_min));
  }
  if (!(drop_height_m >= 0.0) || drop_height_m > 1.0) {
    throw InvalidArgument("TableScene::Options::drop_height_m = " + FormatValue(drop_height_m) +
                          "; must be in [0, 1]");
  }
  positive(time_step_s, "time_step_s");
  positive(max_settle_s, "max_settle_s");
  positive(rest_speed_mps, "rest_speed_mps");
  positive(rest_angular_speed_radps, "rest_angular_speed_radps");
  positive(rest_duration_s, "rest_duration_s");
  if (!(friction >= 0.0)) {
    throw InvalidArgument("TableScene::Options::friction = " + FormatValue(friction) + "; must be >= 0");
  }
}

TableScene::TableScene() : TableScene(Options{}) {}
TableScene::TableScene(Options options) : options_(options) { options_.Validate(); }

PlacedObject TableScene::Place(const TriangleMesh& mesh, std::uint64_t seed) const {
  mesh.Validate();
  if (mesh.num_faces() == 0) throw InvalidArgument("TableScene::Place: the mesh has no faces");
  if (!mesh.vertices.allFinite())
    throw InvalidArgument("TableScene::Place: the mesh has non-finite vertices");
  const Options& o = options_;
  Rng rng(seed, 0);
  PlacedObject out;
  out.scale = o.scale_min == o.scale_max ? o.scale_min : rng.Uniform(o.scale_min, o.scale_max);
  const Eigen::Quaterniond start = rng.UniformRotation();
  const double yaw = rng.Uniform(0.0, 2.0 * M_PI);

  // The body's frame: the mesh's axes at its volume centroid (the centre of mass of a uniform solid). A mesh
  // that encloses no volume (a sheet) uses its vertex mean.
  const Eigen::Matrix3Xd v = mesh.vertices.cast<double>() * out.scale;
  const double side_m = (v.rowwise().maxCoeff() - v.rowwise().minCoeff()).maxCoeff();
  if (!(side_m <= kMaxObjectSideM)) {
    throw InvalidArgument("TableScene::Place: the object is " + FormatValue(side_m) + " m across at scale " +
                          FormatValue(out.scale) + "; a table scene takes objects up to " +
                          FormatValue(kMaxObjectSideM) + " m (TableScene::kMaxObjectSideM)");
  }
  Eigen::Vector3d com = v.rowwise().mean();
  {
    TriangleMesh scaled = mesh;
    scaled.vertices = v.cast<float>();
    if (meshing::SignedVolume(scaled) > 1e-12) com = meshing::VolumeCentroid(scaled);
  }
  std::vector<double> coords(static_cast<std::size_t>(v.size()));
  for (Eigen::Index i = 0; i < v.cols(); ++i) {
    for (int k = 0; k < 3; ++k) coords[static_cast<std::size_t>(3 * i + k)] = v(k, i) - com[k];
  }
  btConvexHullComputer hull;
  hull.compute(coords.data(), 3 * sizeof(double), static_cast<int>(v.cols()), 0.0, 0.0);
  if (hull.vertices.size() < 4) {
    throw InvalidArgument("TableScene::Place: the mesh's convex hull is flat (" +
                          std::to_string(hull.vertices.size()) +
                          " hull vertices); it cannot rest on a table");
  }
  btConvexHullShape shape;
  for (int i = 0; i < hull.vertices.size(); ++i) shape.addPoint(hull.vertices[i], false);
  shape.recalcLocalAabb();
  shape.setMargin(0.0005);

  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher(&config);
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world(&dispatcher, &broadphase, &solver, &config);
  world.setGravity(btVector3(0, 0, -9.81));

  btStaticPlaneShape table_shape(btVector3(0, 0, 1), 0);
  btDefaultMotionState table_motion;
  btRigidBody table(btRigidBody::btRigidBodyConstructionInfo(0.0, &table_motion, &table_shape));
  table.setFriction(o.friction);
  table.setRollingFriction(0.001);
  world.addRigidBody(&table);

  // Release pose: the random orientation, lowest point drop_height_m above the table.
  const Eigen::Matrix3d R0 = start.toRotationMatrix();
  double min_z = std::numeric_limits<double>::infinity();
  for (int i = 0; i < hull.vertices.size(); ++i) {
    const Eigen::Vector3d p(hull.vertices[i].x(), hull.vertices[i].y(), hull.vertices[i].z());
    min_z = std::min(min_z, (R0 * p).z());
  }
  btTransform release;
  release.setIdentity();
  release.setRotation(btQuaternion(start.x(), start.y(), start.z(), start.w()));
  release.setOrigin(btVector3(0, 0, o.drop_height_m - min_z));
  btDefaultMotionState motion(release);
  const btScalar mass = 1.0;
  btVector3 inertia(0, 0, 0);
  shape.calculateLocalInertia(mass, inertia);
  btRigidBody::btRigidBodyConstructionInfo info(mass, &motion, &shape, inertia);
  info.m_friction = o.friction;
  info.m_rollingFriction = 0.001;
  info.m_linearDamping = 0.05;
  info.m_angularDamping = 0.2;
  btRigidBody body(info);
  body.setActivationState(DISABLE_DEACTIVATION);
  world.addRigidBody(&body);

  const int max_steps = static_cast<int>(std::ceil(o.max_settle_s / o.time_step_s));
  const int rest_steps = std::max(1, static_cast<int>(std::ceil(o.rest_duration_s / o.time_step_s)));
  int calm = 0;
  int step = 0;
  for (; step < max_steps && calm < rest_steps; ++step) {
    world.stepSimulation(static_cast<btScalar>(o.time_step_s), 0);
    const bool still = body.getLinearVelocity().length() < o.rest_speed_mps &&
                       body.getAngularVelocity().length() < o.rest_angular_speed_radps;
    calm = still ? calm + 1 : 0;
  }
  out.settled = calm >= rest_steps;
  out.settle_time_s = step * o.time_step_s;
  const btTransform rest = body.getWorldTransform();
  world.removeRigidBody(&body);
  world.removeRigidBody(&table);

  const btQuaternion q = rest.getRotation();
  Eigen::Matrix3d R = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized().toRotationMatrix();
  if (o.random_yaw) R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R;
  // p_S = R (p − com) + t: the centroid over the origin, the lowest vertex on the table.
  const Eigen::Matrix3Xd placed = R * (v.colwise() - com);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = -R * com + Eigen::Vector3d(0, 0, -placed.row(2).minCoeff());
  out.T_S_object = T;
  out.mesh_S = mesh;
  out.mesh_S.vertex_scalar.resize(0);
  out.mesh_S.vertices = (T * v).cast<float>();
  return out;
}

std::string PlacedObject::Report() const {
  std::ostringstream o;
  o.precision(4);
  const Eigen::Vector3d up_in_object = T_S_object.linear().transpose() * Eigen::Vector3d::UnitZ();
  o << "placed at scale " << scale << ", resting with the mesh's (" << up_in_object.x() << ", "
    << up_in_object.y() << ", " << up_in_object.z() << ") up, "
    << (settled ? "at rest after " : "NOT at rest after ") << settle_time_s << " s of simulation";
  return o.str();
}

}  // namespace vhgrasp::sim
