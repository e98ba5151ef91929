#include "vhgrasp/meshing/decimate.hpp"

#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_ratio_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Edge_length_cost.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Midpoint_placement.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>

#include "meshing/cgal_mesh.hpp"

namespace vhgrasp::meshing {

TriangleMesh Decimate(const TriangleMesh& mesh, int max_faces) {
  if (max_faces < 4) {
    throw InvalidArgument("Decimate: max_faces = " + std::to_string(max_faces) + "; must be >= 4");
  }
  detail::RequireClosedSingleComponent(mesh, "Decimate");
  detail::SurfaceMesh m = detail::ToSurfaceMesh(mesh, "Decimate");
  if (static_cast<long long>(m.number_of_faces()) > max_faces) {
    namespace SMS = CGAL::Surface_mesh_simplification;
    const double ratio = static_cast<double>(max_faces) / static_cast<double>(m.number_of_faces());
    SMS::Count_ratio_stop_predicate<detail::SurfaceMesh> stop(ratio);
    try {
      SMS::edge_collapse(m, stop,
                         CGAL::parameters::get_cost(SMS::Edge_length_cost<detail::SurfaceMesh>())
                             .get_placement(SMS::Midpoint_placement<detail::SurfaceMesh>()));
    } catch (const CGAL::Failure_exception& e) {
      throw Error(std::string("Decimate: CGAL failed on a mesh of ") + std::to_string(mesh.num_faces()) +
                  " faces: " + e.what());
    }
    m.collect_garbage();
  }
  return detail::FromSurfaceMesh(m);
}

}  // namespace vhgrasp::meshing
