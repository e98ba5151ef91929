#pragma once
/// \file
/// Umbrella header: every public vhgrasp header.

#include "vhgrasp/core/contact.hpp"
#include "vhgrasp/core/convex_hull_2d.hpp"
#include "vhgrasp/core/error.hpp"
#include "vhgrasp/core/grasp.hpp"
#include "vhgrasp/core/point_cloud.hpp"
#include "vhgrasp/core/random.hpp"
#include "vhgrasp/core/timer.hpp"
#include "vhgrasp/core/triangle_mesh.hpp"
#include "vhgrasp/core/voxel_grid.hpp"
#include "vhgrasp/gpis/gpis.hpp"
#include "vhgrasp/gpis/kernel.hpp"
#include "vhgrasp/io/atomic_write.hpp"
#include "vhgrasp/io/cloud_io.hpp"
#include "vhgrasp/io/contacts_io.hpp"
#include "vhgrasp/io/mesh_io.hpp"
#include "vhgrasp/meshing/marching_cubes.hpp"
#include "vhgrasp/meshing/mesh_utils.hpp"
#include "vhgrasp/perception/normals.hpp"
#include "vhgrasp/perception/segmenter.hpp"
#include "vhgrasp/sim/primitive_scene.hpp"
