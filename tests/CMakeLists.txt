find_package(Catch2 2 REQUIRED)
add_library(disc_catch_main OBJECT support/catch_main.cpp)
target_link_libraries(disc_catch_main PUBLIC Catch2::Catch2)

# Tests may read the real RGB-D frames in ../shared/data beside the checkout.
set(DISC_TEST_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data")

# One host binary per module from tests/<module>/*.cpp (g++), and in a CUDA build one more
# compiled by nvcc from generated translation units that include the same sources, so
# one binary runs both backends and compares them. CUDA binaries carry the ctest label `cuda`.
set(DISC_CUDA_TEST_UNITS 1 CACHE STRING "nvcc translation units per CUDA test binary")

function(disc_test_module module)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(disc_test_${module} ${sources})
  if(module MATCHES "^(io|voxel|geometry|map)$")
    target_link_libraries(disc_test_${module} PRIVATE disc::stb)
  endif()
  target_link_libraries(disc_test_${module} PRIVATE disc::disc disc_catch_main disc_warnings)
  target_compile_definitions(disc_test_${module} PRIVATE DISC_TEST_DATA_DIR="${DISC_TEST_DATA_DIR}")
  add_test(NAME ${module} COMMAND disc_test_${module})
  set_tests_properties(${module} PROPERTIES LABELS host)
  if(DISC_ENABLE_CUDA)
    # DISC_CUDA_TEST_UNITS > 1 spreads the sources over that many translation units: more total
    # work, but a many-core machine (the GPU one) compiles them in parallel.
    list(LENGTH sources count)
    set(units ${DISC_CUDA_TEST_UNITS})
    if(units GREATER count)
      set(units ${count})
    endif()
    set(unity_files "")
    math(EXPR last "${units} - 1")
    foreach(u RANGE ${last})
      set(unity_source "// generated: part ${u} of the ${module} tests for nvcc\n")
      set(i 0)
      foreach(source IN LISTS sources)
        math(EXPR part "${i} % ${units}")
        if(part EQUAL u)
          string(APPEND unity_source "#include \"${source}\"\n")
        endif()
        math(EXPR i "${i} + 1")
      endforeach()
      set(unity ${CMAKE_CURRENT_BINARY_DIR}/${module}_cuda_${u}.cu)
      file(CONFIGURE OUTPUT ${unity} CONTENT "${unity_source}")
      list(APPEND unity_files ${unity})
    endforeach()
    add_executable(disc_test_${module}_cuda ${unity_files})
    if(module MATCHES "^(io|voxel|geometry|map)$")
      target_link_libraries(disc_test_${module}_cuda PRIVATE disc::stb)
    endif()
    target_link_libraries(disc_test_${module}_cuda PRIVATE disc::disc_cuda disc_catch_main disc_warnings)
    target_compile_definitions(disc_test_${module}_cuda PRIVATE
                               DISC_TEST_DATA_DIR="${DISC_TEST_DATA_DIR}")
    add_test(NAME ${module}_cuda COMMAND disc_test_${module}_cuda)
    set_tests_properties(${module}_cuda PROPERTIES LABELS cuda)
    if(module STREQUAL "map")
      # Alone, the parity case is the binary's first use of the host mapper: split over several
      # units it called a null pointer (nvcc keeps a __host__ __device__ lambda's host call
      # pointer per unit; docs/gpu-testing.md).
      add_test(NAME map_cuda_parity_alone
               COMMAND disc_test_map_cuda "host and cuda mappers build the same instances")
      set_tests_properties(map_cuda_parity_alone PROPERTIES LABELS cuda)
    endif()
  endif()
endfunction()

foreach(module IN ITEMS core hash voxel io spatial geometry cluster features map eval sim)
  disc_test_module(${module})
endforeach()

# The package is usable both ways: installed + find_package, and add_subdirectory.
foreach(mode IN ITEMS package subdirectory)
  add_test(NAME consumer_${mode}
    COMMAND ${CMAKE_COMMAND} -DMODE=${mode} -DDISC_SOURCE_DIR=${PROJECT_SOURCE_DIR}
            -DDISC_BINARY_DIR=${PROJECT_BINARY_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_${mode}
            -DCXX=${CMAKE_CXX_COMPILER} -P ${CMAKE_CURRENT_SOURCE_DIR}/package/run_consumer.cmake)
  set_tests_properties(consumer_${mode} PROPERTIES LABELS "host;package")
endforeach()

# The command-line tools (examples/eval, examples/replay) run as a user runs them, on files the
# tests write and on the real frames in ../shared/data; host only (g++), whichever compiler built
# the tools.
if(DISC_BUILD_EXAMPLES)
  file(GLOB tools_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/*.cpp)
  find_program(DISC_PYTHON3 python3)
  set(export_script ${PROJECT_SOURCE_DIR}/examples/python/export_inference.py)
  add_executable(disc_test_tools ${tools_sources})
  target_link_libraries(disc_test_tools PRIVATE disc::disc disc::stb disc_catch_main disc_warnings)
  target_include_directories(disc_test_tools PRIVATE ${PROJECT_SOURCE_DIR}/examples)
  target_compile_definitions(disc_test_tools PRIVATE
    DISC_TEST_DATA_DIR="${DISC_TEST_DATA_DIR}" DISC_EVAL_EXE="$<TARGET_FILE:disc_eval>"
    DISC_REPLAY_EXE="$<TARGET_FILE:disc_replay>" DISC_PYTHON3="${DISC_PYTHON3}"
    DISC_EXPORT_SCRIPT="${export_script}")
  add_dependencies(disc_test_tools disc_eval disc_replay)
  add_test(NAME tools COMMAND disc_test_tools)
  set_tests_properties(tools PROPERTIES LABELS host)
  # The Python exporter's fake mode needs only python3's standard library; without python3 the
  # test reports itself skipped.
  if(DISC_PYTHON3)
    add_test(NAME tools_inference_fake COMMAND disc_test_tools "[fake]")
  else()
    add_test(NAME tools_inference_fake COMMAND ${CMAKE_COMMAND} -E echo "SKIPPED: no python3")
    set_tests_properties(tools_inference_fake PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED")
  endif()
  set_tests_properties(tools_inference_fake PROPERTIES LABELS host)
endif()

# The library holds no extended __host__ __device__ lambdas (tests/support/no_hd_lambdas.cmake).
add_test(NAME no_hd_lambdas
         COMMAND ${CMAKE_COMMAND} -DDIR=${PROJECT_SOURCE_DIR}/include -P
                 ${CMAKE_CURRENT_SOURCE_DIR}/support/no_hd_lambdas.cmake)
set_tests_properties(no_hd_lambdas PROPERTIES LABELS host)
