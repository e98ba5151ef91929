# Thin command-line tools (design §7): parse flags into Options, read, run, write, print.
# The code version recorded by vhgrasp-eval's run.json: the project version and, in a git checkout, the commit
# and whether the tree was dirty, taken at every build (a configure-time value went stale with every commit).
add_custom_target(vhgrasp_code_version
                  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
                          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/generated/code_version.hpp
                          -P ${PROJECT_SOURCE_DIR}/cmake/code_version.cmake
                  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/generated/code_version.hpp
                  COMMENT "code version for run.json")
foreach(verb segment synth fuse quality plan score objects sim eval datagen)
  add_executable(vhgrasp_${verb} vhgrasp_${verb}.cpp)
  set_target_properties(vhgrasp_${verb} PROPERTIES OUTPUT_NAME vhgrasp-${verb}
                                                   RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  target_link_libraries(vhgrasp_${verb} PRIVATE vhgrasp::vhgrasp CLI11::CLI11 nlohmann_json::nlohmann_json)
  target_compile_options(vhgrasp_${verb} PRIVATE -Wall -Wextra)  # as the library (less -Wpedantic)
  target_compile_definitions(vhgrasp_${verb} PRIVATE VHGRASP_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  install(TARGETS vhgrasp_${verb} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()
target_compile_definitions(vhgrasp_eval PRIVATE VHGRASP_SOURCE_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools")
foreach(verb eval datagen)
  target_include_directories(vhgrasp_${verb} PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
  add_dependencies(vhgrasp_${verb} vhgrasp_code_version)
endforeach()
install(FILES eval/plot_eval.py DESTINATION ${CMAKE_INSTALL_DATADIR}/vhgrasp)
