# Installs the build into a scratch prefix and builds a tiny outside project against it with
# find_package(vhgrasp CONFIG REQUIRED), then runs it.
set(consumer_flags "")
if(VHGRASP_SANITIZE)
  set(consumer_flags "-fsanitize=address,undefined")
endif()
add_test(NAME packaging.find_package_consumer
         COMMAND ${CMAKE_COMMAND}
                 -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
                 -DCONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -DCONSUMER_FLAGS=${consumer_flags}
                 -DGENERATOR=${CMAKE_GENERATOR}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
set_tests_properties(packaging.find_package_consumer PROPERTIES LABELS "packaging" TIMEOUT 300)
