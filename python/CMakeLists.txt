# The Python module `vhgrasp` (pybind11), for Debian's /usr/bin/python3. Not built under the sanitizers (the
# interpreter is not instrumented).
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The interpreter the module is built for")
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3 COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 CONFIG REQUIRED)
find_package(CLI11 REQUIRED)
pybind11_add_module(vhgrasp_python vhgrasp_module.cpp)
set_target_properties(vhgrasp_python PROPERTIES OUTPUT_NAME vhgrasp
                                                LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python
                                                INSTALL_RPATH "$ORIGIN/../..")
target_link_libraries(vhgrasp_python PRIVATE vhgrasp::vhgrasp CLI11::CLI11 nlohmann_json::nlohmann_json)
# The tools' option set (tools/cli_common.hpp): keyword arguments are parsed as vhgrasp-plan parses its flags.
target_include_directories(vhgrasp_python PRIVATE ${PROJECT_SOURCE_DIR}/tools)
target_compile_definitions(vhgrasp_python PRIVATE VHGRASP_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
install(TARGETS vhgrasp_python LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/python3/dist-packages)
