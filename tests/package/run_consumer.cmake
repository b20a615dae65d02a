# ctest driver: builds and runs tests/package/consumer against disc, either installed into a
# scratch prefix (MODE=package) or pulled in with add_subdirectory (MODE=subdirectory).
function(run)
  execute_process(COMMAND ${ARGV} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGV}")
  endif()
endfunction()

file(REMOVE_RECURSE ${WORK_DIR})
set(args -S ${DISC_SOURCE_DIR}/tests/package/consumer -B ${WORK_DIR}/build -DCMAKE_CXX_COMPILER=${CXX}
         -DCMAKE_BUILD_TYPE=Release)
if(MODE STREQUAL "package")
  run(${CMAKE_COMMAND} --install ${DISC_BINARY_DIR} --prefix ${WORK_DIR}/prefix)
  list(APPEND args "-DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix;$ENV{CMAKE_PREFIX_PATH}")
else()
  list(APPEND args -DDISC_CONSUMER_MODE=subdirectory -DDISC_SOURCE_DIR=${DISC_SOURCE_DIR}
       -DDISC_BUILD_TESTS=OFF -DDISC_BUILD_BENCH=OFF -DDISC_BUILD_EXAMPLES=OFF)
endif()
run(${CMAKE_COMMAND} ${args})
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run(${WORK_DIR}/build/consumer)
