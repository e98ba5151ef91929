# Thin command-line tools (design §7): parse flags into Options, read, run, write, print.
# The code version recorded by vhgrasp-eval's run.json: the project version and, in a git checkout, the commit.
set(VHGRASP_CODE_VERSION "${PROJECT_VERSION}")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --abbrev=12
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE VHGRASP_GIT_DESCRIBE
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE git_result)
  if(git_result EQUAL 0 AND VHGRASP_GIT_DESCRIBE)
    set(VHGRASP_CODE_VERSION "${PROJECT_VERSION}+${VHGRASP_GIT_DESCRIBE}")
  endif()
endif()
foreach(verb segment synth fuse quality plan score objects sim eval)
  add_executable(vhgrasp_${verb} vhgrasp_${verb}.cpp)
  set_target_properties(vhgrasp_${verb} PROPERTIES OUTPUT_NAME vhgrasp-${verb}
                                                   RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  target_link_libraries(vhgrasp_${verb} PRIVATE vhgrasp::vhgrasp CLI11::CLI11 nlohmann_json::nlohmann_json)
  target_compile_options(vhgrasp_${verb} PRIVATE -Wall -Wextra)  # as the library (less -Wpedantic)
  target_compile_definitions(vhgrasp_${verb} PRIVATE VHGRASP_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  install(TARGETS vhgrasp_${verb} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()
target_compile_definitions(vhgrasp_eval PRIVATE VHGRASP_SOURCE_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools"
                                                VHGRASP_CODE_VERSION="${VHGRASP_CODE_VERSION}")
install(FILES eval/plot_eval.py DESTINATION ${CMAKE_INSTALL_DATADIR}/vhgrasp)
