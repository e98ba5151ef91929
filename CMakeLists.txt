cmake_minimum_required(VERSION 3.22)
# C is enabled because PCL's CMake config pulls VTK, whose targets name MPI::MPI_C (design §10).
project(vhgrasp VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Visuo-haptic grasping of unknown objects (GPIS + 3D CNN)")

option(VHGRASP_BUILD_TESTS "Build the GoogleTest suite and register it with CTest" ON)
option(VHGRASP_BUILD_TOOLS "Build the vhgrasp-* command-line tools" ON)
option(VHGRASP_BUILD_BENCHMARKS "Build the Google Benchmark programs in tests/bench" OFF)
option(VHGRASP_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VHGRASP_BUILD_PYTHON "Build the Python module vhgrasp (pybind11; off under the sanitizers)" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

if(VHGRASP_SANITIZE)
  # Under ASan, Eigen stops trusting glibc's 16-byte aligned malloc and switches to its own offset allocations,
  # while the (uninstrumented) PCL libraries keep plain malloc: a cloud allocated on one side and freed on the
  # other then trips ASan ("free on address which was not malloc()-ed"). glibc on 64-bit does align to 16 bytes,
  # which is all Eigen needs without -mavx, so keep both sides on plain malloc (src/CMakeLists.txt exports the
  # definition, so that programs built against a sanitized install get it too).
  # The same goes for whole clouds: PCL's libraries are C++14, where PCL_MAKE_ALIGNED_OPERATOR_NEW gives
  # pcl::PointCloud Eigen's operator new (malloc), while in C++17 and later Eigen drops that operator, so a cloud
  # PCL allocates (the supervoxels' voxel clouds, LCCP) and a shared_ptr deleter instantiated here frees is
  # "malloc vs operator delete" to ASan. EIGEN_HAS_CXX17_OVERALIGN=0 keeps Eigen's operator on this side too.
  # Outside the sanitizers both sides end in glibc's malloc/free, so the Release build is left as it is.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1 EIGEN_HAS_CXX17_OVERALIGN=0)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

# --- dependencies (tools/install_deps.sh installs them all) ---
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(MPI COMPONENTS C)
find_package(PCL 1.13 REQUIRED COMPONENTS common io search kdtree filters sample_consensus segmentation
             features surface)
find_package(assimp REQUIRED)
find_package(NLopt REQUIRED)
find_package(Qhull REQUIRED)
find_package(fcl 0.7 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # SHA-256 of data-set files
find_package(CGAL 5.5 REQUIRED)
include(CGAL_Eigen3_support)  # CGAL::Eigen3_support: the skeleton's solver
find_package(embree 3 REQUIRED)  # the depth camera's ray casting (target: embree)
find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet)  # resting poses (Debian's BulletConfig has relative paths)

add_subdirectory(src)
if(VHGRASP_BUILD_TOOLS)
  find_package(CLI11 REQUIRED)
  add_subdirectory(tools)
endif()
if(VHGRASP_BUILD_PYTHON AND NOT VHGRASP_SANITIZE)
  add_subdirectory(python)
endif()
if(VHGRASP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# --- install and package export: find_package(vhgrasp CONFIG REQUIRED) ---
include(CMakePackageConfigHelpers)
install(DIRECTORY include/vhgrasp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS vhgrasp EXPORT vhgraspTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT vhgraspTargets NAMESPACE vhgrasp:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vhgrasp)
configure_package_config_file(cmake/vhgraspConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/vhgraspConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vhgrasp)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/vhgraspConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/vhgraspConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/vhgraspConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/vhgrasp)
install(DIRECTORY data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/vhgrasp)
install(DIRECTORY models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/vhgrasp/models FILES_MATCHING PATTERN "*.vgnn" PATTERN "*.md" PATTERN "*.png")
