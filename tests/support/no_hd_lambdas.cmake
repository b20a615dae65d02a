# Fails when a library header holds an extended __host__ __device__ lambda (`[...] DISC_HD`):
# nvcc calls such lambdas on the host through a per-translation-unit pointer that can be null in
# programs of several .cu files (docs/gpu-testing.md, "An nvcc bug"). Use a named functor.
# Usage: cmake -DDIR=<include dir> -P no_hd_lambdas.cmake
file(GLOB_RECURSE headers "${DIR}/*.hpp")
set(found "")
foreach(header IN LISTS headers)
  file(STRINGS "${header}" lines REGEX "\\][ ]*DISC_HD[ ]*\\(")
  foreach(line IN LISTS lines)
    string(STRIP "${line}" line)
    file(RELATIVE_PATH name "${DIR}" "${header}")
    string(APPEND found "  ${name}: ${line}\n")
  endforeach()
endforeach()
if(found)
  message(FATAL_ERROR "DISC_HD lambdas in library headers (make them named functors):\n${found}")
endif()
message(STATUS "no DISC_HD lambdas in ${DIR}")
