# Thin command-line tools (design §7): parse flags into Options, read, run, write, print.
foreach(verb segment synth fuse quality plan score objects sim)
  add_executable(vhgrasp_${verb} vhgrasp_${verb}.cpp)
  set_target_properties(vhgrasp_${verb} PROPERTIES OUTPUT_NAME vhgrasp-${verb}
                                                   RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  target_link_libraries(vhgrasp_${verb} PRIVATE vhgrasp::vhgrasp CLI11::CLI11 nlohmann_json::nlohmann_json)
  target_compile_definitions(vhgrasp_${verb} PRIVATE VHGRASP_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  install(TARGETS vhgrasp_${verb} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()
