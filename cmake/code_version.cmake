# Writes OUT, a header defining VHGRASP_CODE_VERSION: VERSION and, in a git checkout, `git describe --always
# --dirty` of SOURCE_DIR as it is when the build runs (not when it was configured). Run at every build by the
# vhgrasp_code_version target; the file is rewritten only when the text changes, so nothing recompiles
# otherwise.
set(code_version "${VERSION}")
find_package(Git QUIET)
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --abbrev=12
                  WORKING_DIRECTORY ${SOURCE_DIR} OUTPUT_VARIABLE describe
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE result)
  if(result EQUAL 0 AND describe)
    set(code_version "${VERSION}+${describe}")
  endif()
endif()
set(text "// Written by cmake/code_version.cmake at build time.\n#pragma once\n#define VHGRASP_CODE_VERSION \"${code_version}\"\n")
set(old "")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUT}" "${text}")
endif()
