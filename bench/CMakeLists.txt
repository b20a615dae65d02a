find_package(benchmark REQUIRED)

# One binary, disc_bench: compiled by g++ in a host-only build, and by nvcc from one generated
# translation unit (holding both backends' benchmarks) in a CUDA build.
file(GLOB_RECURSE DISC_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cpp)
list(FILTER DISC_BENCH_SOURCES EXCLUDE REGEX "/(support|large_scene)/")
if(DISC_ENABLE_CUDA)
  set(unity_source "// generated: every benchmark in one nvcc translation unit\n")
  foreach(source IN LISTS DISC_BENCH_SOURCES)
    string(APPEND unity_source "#include \"${source}\"\n")
  endforeach()
  file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/disc_bench.cu CONTENT "${unity_source}")
  add_executable(disc_bench ${CMAKE_CURRENT_BINARY_DIR}/disc_bench.cu)
  target_link_libraries(disc_bench PRIVATE disc::disc_cuda)
else()
  add_executable(disc_bench ${DISC_BENCH_SOURCES})
endif()
target_link_libraries(disc_bench PRIVATE disc::disc disc::stb disc_warnings benchmark::benchmark_main)
target_include_directories(disc_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(disc_bench PRIVATE DISC_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

# disc_large_scene: the end-to-end mapping benchmark, its own program (a long run with a CSV,
# not a Google Benchmark); nvcc compiles it from a generated .cu in a CUDA build.
if(DISC_ENABLE_CUDA)
  set(large_scene_cu ${CMAKE_CURRENT_BINARY_DIR}/disc_large_scene.cu)
  file(CONFIGURE OUTPUT ${large_scene_cu}
       CONTENT "#include \"${CMAKE_CURRENT_SOURCE_DIR}/large_scene/main.cpp\"\n")
  add_executable(disc_large_scene ${large_scene_cu})
  target_link_libraries(disc_large_scene PRIVATE disc::disc_cuda)
else()
  add_executable(disc_large_scene large_scene/main.cpp)
endif()
target_link_libraries(disc_large_scene PRIVATE disc::disc disc_warnings)
target_include_directories(disc_large_scene PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
                                                    ${PROJECT_SOURCE_DIR}/examples)
