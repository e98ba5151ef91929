#include "vhgrasp/meshing/decimate.hpp"

#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/stitch_borders.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_ratio_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Edge_length_cost.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Midpoint_placement.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>

#include <iterator>
#include <vector>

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

TriangleMesh ClosedCopy(const TriangleMesh& mesh) {
  const EdgeReport before = AnalyzeEdges(mesh);
  if (mesh.num_faces() > 0 && before.boundary_edges == 0 && before.nonmanifold_edges == 0 &&
      before.misoriented_edges == 0) {
    return LargestComponent(mesh);
  }
  namespace PMP = CGAL::Polygon_mesh_processing;
  std::vector<detail::Point> points;
  points.reserve(static_cast<std::size_t>(mesh.num_vertices()));
  for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v) {
    const Eigen::Vector3f p = mesh.vertices.col(v);
    points.emplace_back(p.x(), p.y(), p.z());
  }
  std::vector<std::vector<std::size_t>> polygons;
  polygons.reserve(static_cast<std::size_t>(mesh.num_faces()));
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    polygons.push_back({static_cast<std::size_t>(mesh.faces(0, f)),
                        static_cast<std::size_t>(mesh.faces(1, f)),
                        static_cast<std::size_t>(mesh.faces(2, f))});
  }
  detail::SurfaceMesh m;
  try {
    PMP::repair_polygon_soup(points, polygons);
    PMP::orient_polygon_soup(points, polygons);  // splits the vertices where it cannot stay manifold
    PMP::polygon_soup_to_polygon_mesh(points, polygons, m);
    PMP::stitch_borders(m);
    std::vector<detail::SurfaceMesh::Halfedge_index> borders;
    PMP::extract_boundary_cycles(m, std::back_inserter(borders));
    for (const auto h : borders) {
      std::vector<detail::SurfaceMesh::Face_index> patch;
      PMP::triangulate_hole(m, h, std::back_inserter(patch));
    }
  } catch (const CGAL::Failure_exception& e) {
    throw InvalidArgument(std::string("ClosedCopy: CGAL failed on a mesh of ") +
                          std::to_string(mesh.num_faces()) + " faces: " + e.what());
  }
  m.collect_garbage();
  TriangleMesh out = LargestComponent(detail::FromSurfaceMesh(m));
  if (SignedVolume(out) < 0.0) out.faces.row(1).swap(out.faces.row(2));
  const EdgeReport after = AnalyzeEdges(out);
  if (after.boundary_edges > 0 || after.nonmanifold_edges > 0 || after.misoriented_edges > 0) {
    throw InvalidArgument("ClosedCopy: " + std::to_string(before.boundary_edges) + " open and " +
                          std::to_string(before.nonmanifold_edges) + " non-manifold edges left " +
                          std::to_string(after.boundary_edges) + " open and " +
                          std::to_string(after.nonmanifold_edges) + " non-manifold after the repair");
  }
  return out;
}

}  // namespace vhgrasp::meshing
