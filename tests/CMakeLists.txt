include(GoogleTest)
# Fixtures in data/ and the optional real data beside the checkout are found through compile definitions.
get_filename_component(VHGRASP_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
add_executable(vhgrasp_tests
  core/closest_points_test.cpp
  core/core_test.cpp
  core/worker_pool_test.cpp
  core/thread_pool_test.cpp
  hand/closer_test.cpp
  hand/collision_test.cpp
  hand/hand_model_test.cpp
  io/cloud_io_test.cpp
  io/mesh_io_test.cpp
  io/contacts_io_test.cpp
  io/grasps_io_test.cpp
  io/json_depth_test.cpp
  features/voxel_view_test.cpp
  gpis/gpis_test.cpp
  meshing/collision_mesh_test.cpp
  meshing/decimate_test.cpp
  meshing/meshing_test.cpp
  meshing/skeleton_test.cpp
  nn/network_test.cpp
  quality/force_closure_test.cpp
  quality/grasp_quality_test.cpp
  perception/segmenter_test.cpp
  perception/symmetry_test.cpp
  pipeline/pipeline_test.cpp
  pipeline/simulation_test.cpp
  scoring/scorer_test.cpp
  eval/evaluation_test.cpp
  datagen/dataset_test.cpp
  planning/planning_test.cpp
  sim/primitive_scene_test.cpp
  sim/object_test.cpp
  sim/world_test.cpp
  exploration/touch_planner_test.cpp
)
# src/: the header-only private worker pool is tested directly (core/worker_pool_test.cpp), and so are the
# closed-form FCL bounds of src/meshing/fcl_mesh.hpp, against FCL's own distances (hence fcl).
target_include_directories(vhgrasp_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(vhgrasp_tests PRIVATE vhgrasp::vhgrasp fcl GTest::gtest GTest::gtest_main)
target_compile_options(vhgrasp_tests PRIVATE -Wall -Wextra)
target_compile_definitions(vhgrasp_tests PRIVATE
  VHGRASP_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  VHGRASP_SHARED_DATA_DIR="${VHGRASP_SHARED_DATA}")
gtest_discover_tests(vhgrasp_tests DISCOVERY_TIMEOUT 60)

# Counts the global operator new, so in a binary of its own.
add_executable(vhgrasp_alloc_tests nn/allocation_test.cpp)
target_include_directories(vhgrasp_alloc_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(vhgrasp_alloc_tests PRIVATE vhgrasp::vhgrasp GTest::gtest GTest::gtest_main)
target_compile_options(vhgrasp_alloc_tests PRIVATE -Wall -Wextra)
target_compile_definitions(vhgrasp_alloc_tests PRIVATE
  VHGRASP_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
  VHGRASP_SHARED_DATA_DIR="${VHGRASP_SHARED_DATA}")
gtest_discover_tests(vhgrasp_alloc_tests DISCOVERY_TIMEOUT 60)

# Parity of the engine with PyTorch (Debian's python3-torch through /usr/bin/python3; skipped without it).
add_executable(vhgrasp_nn_eval nn/nn_eval.cpp)
target_link_libraries(vhgrasp_nn_eval PRIVATE vhgrasp::vhgrasp)
target_compile_options(vhgrasp_nn_eval PRIVATE -Wall -Wextra)
add_test(NAME nn.torch_parity COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/nn/torch_parity.py
                                      $<TARGET_FILE:vhgrasp_nn_eval>)
set_tests_properties(nn.torch_parity PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
                     ENVIRONMENT "OMP_NUM_THREADS=1")

add_subdirectory(packaging)
if(VHGRASP_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

if(VHGRASP_BUILD_TOOLS)
  add_test(NAME tools.cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/cli_test.sh ${PROJECT_BINARY_DIR}/bin
                                  ${PROJECT_SOURCE_DIR}/data)
  # The sanitizer build runs it 3-5x slower (about 9 min idle, over 15 beside other work). A high COST makes
  # ctest -j start it first, beside the others, instead of last and alone (on a fresh clone ctest has no timings
  # of its own to order by).
  set_tests_properties(tools.cli PROPERTIES LABELS "tools" TIMEOUT 1500 COST 10000)
endif()

if(TARGET vhgrasp_python AND VHGRASP_BUILD_TOOLS)
  # The Python module with pytest (Debian's /usr/bin/python3 and python3-pytest).
  add_test(NAME python.module COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python.module PROPERTIES LABELS "python" TIMEOUT 300
                       ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;VHGRASP_BIN=${PROJECT_BINARY_DIR}/bin;VHGRASP_DATA=${PROJECT_SOURCE_DIR}/data")
endif()
if(VHGRASP_BUILD_TOOLS)
  # A small data set killed and resumed, read by numpy (Release pass: labelled slow, see .ci/run).
  add_test(NAME tools.datagen COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/datagen_test.sh ${PROJECT_BINARY_DIR}/bin
                                      ${PROJECT_SOURCE_DIR}/data)
  set_tests_properties(tools.datagen PROPERTIES LABELS "tools;slow" TIMEOUT 600 COST 5000)
  # The documentation against the tools' --help, the README's example and links.
  add_test(NAME tools.docs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/docs_test.sh ${PROJECT_BINARY_DIR}/bin)
  set_tests_properties(tools.docs PROPERTIES LABELS "tools" TIMEOUT 120)
  # tools/train/train.py on a tiny data set made here (Release pass: labelled slow; skipped without torch).
  add_test(NAME train.tiny COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/train/train_test.sh ${PROJECT_BINARY_DIR}/bin
                                   ${PROJECT_SOURCE_DIR}/data $<TARGET_FILE:vhgrasp_nn_eval>)
  set_tests_properties(train.tiny PROPERTIES LABELS "slow" TIMEOUT 600 SKIP_RETURN_CODE 77)
  # The Slurm scripts on a one-node cluster started for the test (skipped when its daemons cannot start).
  add_test(NAME tools.slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_test.sh ${PROJECT_BINARY_DIR}/bin
                                    ${PROJECT_SOURCE_DIR}/data)
  set_tests_properties(tools.slurm PROPERTIES LABELS "tools;slow" TIMEOUT 300 SKIP_RETURN_CODE 77 RUN_SERIAL ON)
endif()

# Slow statistical tests, labelled "slow" (left out of the sanitizer run; see .ci/run).
add_executable(vhgrasp_slow_tests slow/pg_spread_test.cpp slow/scene_and_fit_test.cpp)
target_include_directories(vhgrasp_slow_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(vhgrasp_slow_tests PRIVATE vhgrasp::vhgrasp GTest::gtest GTest::gtest_main)
target_compile_options(vhgrasp_slow_tests PRIVATE -Wall -Wextra)
target_compile_definitions(vhgrasp_slow_tests PRIVATE VHGRASP_DATA_DIR="${PROJECT_SOURCE_DIR}/data"
                                                  VHGRASP_SHARED_DATA_DIR="${VHGRASP_SHARED_DATA}")
gtest_discover_tests(vhgrasp_slow_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS slow TIMEOUT 1200)
