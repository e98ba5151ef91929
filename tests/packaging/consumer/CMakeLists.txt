cmake_minimum_required(VERSION 3.22)
project(vhgrasp_consumer CXX)
find_package(vhgrasp 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE vhgrasp::vhgrasp)
# The README's library example, built against the installed package as a user would.
add_executable(plan_grasps ${CMAKE_CURRENT_LIST_DIR}/../../../docs/examples/plan_grasps.cpp)
target_link_libraries(plan_grasps PRIVATE vhgrasp::vhgrasp)
