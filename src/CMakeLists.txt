add_library(vhgrasp SHARED
  core/closest_points.cpp
  core/contact.cpp
  core/data_files.cpp
  core/convex_hull_2d.cpp
  core/error.cpp
  core/friction.cpp
  core/point_cloud.cpp
  core/random.cpp
  core/sampling.cpp
  core/thread_pool.cpp
  core/timer.cpp
  core/triangle_mesh.cpp
  hand/closer.cpp
  hand/collision.cpp
  hand/hand_model.cpp
  io/atomic_write.cpp
  io/cloud_io.cpp
  io/contacts_io.cpp
  io/file_hash.cpp
  io/json_read.cpp
  io/grasps_io.cpp
  io/mesh_io.cpp
  features/voxel_view.cpp
  gpis/gpis.cpp
  gpis/kernel.cpp
  meshing/marching_cubes.cpp
  meshing/collision_mesh.cpp
  meshing/decimate.cpp
  meshing/mesh_utils.cpp
  meshing/skeleton.cpp
  nn/kernels_avx2.cpp
  nn/kernels_avx512.cpp
  nn/kernels_portable.cpp
  nn/layers.cpp
  nn/network.cpp
  nn/vgnn_format.cpp
  nn/tensor.cpp
  perception/normals.cpp
  quality/force_closure.cpp
  quality/execution.cpp
  quality/grasp_quality.cpp
  quality/wrench_space.cpp
  perception/lccp.cpp
  perception/segmentation_score.cpp
  perception/segmenter.cpp
  perception/symmetry.cpp
  pipeline/pipeline.cpp
  pipeline/simulation.cpp
  eval/evaluation.cpp
  datagen/dataset.cpp
  planning/geometric_filter.cpp
  planning/grasp_trial.cpp
  planning/skeleton_planner.cpp
  planning/surface_planner.cpp
  exploration/touch_explorer.cpp
  exploration/touch_planner.cpp
  scoring/grasp_network.cpp
  scoring/grasp_views.cpp
  scoring/scorer.cpp
  sim/camera.cpp
  sim/depth_camera.cpp
  sim/object_generator.cpp
  sim/object_library.cpp
  sim/primitive_scene.cpp
  sim/scene_simulator.cpp
  sim/surface_error.cpp
  sim/table_scene.cpp
  sim/touch_simulator.cpp
)
add_library(vhgrasp::vhgrasp ALIAS vhgrasp)
# The convolution and dot-product kernels: one translation unit per instruction set, picked at run time
# (nn/kernels.hpp); the rest of the library stays at the baseline x86-64 instruction set.
set_source_files_properties(nn/kernels_portable.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=fast")
set_source_files_properties(nn/kernels_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-ffp-contract=fast")
set_source_files_properties(nn/kernels_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f;-mavx2;-mfma;-ffp-contract=fast")
set_target_properties(vhgrasp PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
                                         EXPORT_NAME vhgrasp)
target_compile_features(vhgrasp PUBLIC cxx_std_20)
# GCC 12's -Wrestrict misfires inside libstdc++'s std::string concatenation (GCC bug 105329).
target_compile_options(vhgrasp PRIVATE -Wall -Wextra -Wpedantic $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
target_include_directories(vhgrasp
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${PROJECT_SOURCE_DIR}/src)
# Public headers use only Eigen; everything else is an implementation detail.
target_link_libraries(vhgrasp
  PUBLIC Eigen3::Eigen
  PRIVATE ${PCL_LIBRARIES} assimp::assimp NLopt::nlopt Qhull::qhull_r fcl nlohmann_json::nlohmann_json Threads::Threads
          CGAL::CGAL CGAL::Eigen3_support embree PkgConfig::BULLET OpenSSL::Crypto ${CMAKE_DL_LIBS})
target_include_directories(vhgrasp SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(vhgrasp PRIVATE ${PCL_DEFINITIONS})
# Where the source tree's shipped files are (core/data_files.cpp looks beside the installed library first).
set_source_files_properties(core/data_files.cpp PROPERTIES
                            COMPILE_DEFINITIONS VHGRASP_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
if(VHGRASP_SANITIZE)
  target_compile_definitions(vhgrasp PUBLIC EIGEN_MALLOC_ALREADY_ALIGNED=1 EIGEN_HAS_CXX17_OVERALIGN=0)  # see the top-level CMakeLists.txt
endif()
