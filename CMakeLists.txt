cmake_minimum_required(VERSION 3.24)
project(disc VERSION 0.1.0 DESCRIPTION "GPU-first open-set 3D semantic mapping" LANGUAGES CXX)

include(CheckLanguage)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# CUDA is on by default where a CUDA compiler exists; a plain g++ build needs no nvcc at all.
check_language(CUDA)
set(_disc_cuda_default OFF)
if(CMAKE_CUDA_COMPILER)
  set(_disc_cuda_default ON)
endif()
option(DISC_ENABLE_CUDA "Build the CUDA backend's tests, benchmarks and examples" ${_disc_cuda_default})
option(DISC_BUILD_TESTS "Build the tests" ${PROJECT_IS_TOP_LEVEL})
option(DISC_BUILD_BENCH "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(DISC_BUILD_EXAMPLES "Build the examples" ${PROJECT_IS_TOP_LEVEL})
# libFuzzer targets with ASan + UBSan (tests/fuzz, scripts/fuzz.sh); needs Clang.
option(DISC_BUILD_FUZZERS "Build the libFuzzer targets (Clang only)" OFF)

if(DISC_ENABLE_CUDA)
  if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES AND NOT DEFINED ENV{CUDAARCHS})
    set(CMAKE_CUDA_ARCHITECTURES 90)  # Hopper (H100/H200), the cards disc is tuned on
  endif()
  enable_language(CUDA)
  find_package(CUDAToolkit REQUIRED)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(disc_dependencies)

add_library(disc INTERFACE)
add_library(disc::disc ALIAS disc)
target_include_directories(disc INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                          $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(disc INTERFACE cxx_std_20)
target_link_libraries(disc INTERFACE disc::cccl Eigen3::Eigen OpenMP::OpenMP_CXX)
# Every user of disc's CUDA side needs these: DISC_HD lambdas and constexpr functions on device,
# and OpenMP for the host backend inside .cu translation units.
# C++20 for nvcc too, unless the consumer picked a CUDA_STANDARD itself (cxx_std_20 covers host
# compilers only, and CMake before 3.26 knows no C++20 flag for nvcc).
target_compile_options(disc INTERFACE
  $<$<COMPILE_LANGUAGE:CUDA>:--extended-lambda --expt-relaxed-constexpr -Xcompiler=-fopenmp>
  $<$<AND:$<COMPILE_LANGUAGE:CUDA>,$<NOT:$<BOOL:$<TARGET_PROPERTY:CUDA_STANDARD>>>>:-std=c++20>)

# disc::disc_cuda: disc plus the CUDA libraries its CUDA backend calls (cuBLAS for the feature
# GEMMs); link it from programs compiled with nvcc.
set(_disc_export_targets disc)
if(DISC_ENABLE_CUDA)
  add_library(disc_cuda INTERFACE)
  add_library(disc::disc_cuda ALIAS disc_cuda)
  target_link_libraries(disc_cuda INTERFACE disc CUDA::cudart CUDA::cublas)
  list(APPEND _disc_export_targets disc_cuda)
endif()

# Warnings are errors in disc's own tests, benchmarks and examples (never imposed on users).
add_library(disc_warnings INTERFACE)
target_compile_options(disc_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Werror>
  $<$<COMPILE_LANGUAGE:CUDA>:-Werror=all-warnings -Xcompiler=-Wall,-Wextra,-Werror
                             --diag-suppress=20011,20012,20013,20014,20015>)
# g++ 13 reports -Wstringop-overflow false positives inside libstdc++/Thrust code that nvcc's
# host pass instantiates (GCC bugs 106199/109717); g++ 12 (CI) does not, so only 13+ skips it.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_GREATER_EQUAL 13)
  target_compile_options(disc_warnings INTERFACE
    $<$<COMPILE_LANGUAGE:CUDA>:-Xcompiler=-Wno-stringop-overflow>
    $<$<COMPILE_LANGUAGE:CXX>:-Wno-stringop-overflow>)
endif()

# disc/io/depth_image.hpp decodes PNG with stb_image (Debian's libstb-dev: header + libstb.so);
# the tests and examples that read depth images link disc::stb.
if(DISC_BUILD_TESTS OR DISC_BUILD_EXAMPLES OR DISC_BUILD_BENCH OR DISC_BUILD_FUZZERS)
  find_path(DISC_STB_INCLUDE_DIR stb/stb_image.h REQUIRED)
  find_library(DISC_STB_LIBRARY stb REQUIRED)
  add_library(disc::stb INTERFACE IMPORTED)
  set_target_properties(disc::stb PROPERTIES INTERFACE_INCLUDE_DIRECTORIES ${DISC_STB_INCLUDE_DIR}
                                             INTERFACE_LINK_LIBRARIES ${DISC_STB_LIBRARY})
endif()

if(DISC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DISC_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "DISC_BUILD_FUZZERS needs Clang (libFuzzer); configure with "
                        "-DCMAKE_CXX_COMPILER=clang++ (scripts/fuzz.sh does)")
  endif()
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
if(DISC_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(DISC_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

# Package: find_package(disc CONFIG REQUIRED) then target_link_libraries(app PRIVATE disc::disc).
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS ${_disc_export_targets} EXPORT disc-targets)
set(DISC_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/disc)
install(EXPORT disc-targets NAMESPACE disc:: DESTINATION ${DISC_CMAKE_DIR})
configure_package_config_file(cmake/disc-config.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/disc-config.cmake INSTALL_DESTINATION ${DISC_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/disc-config-version.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/disc-config.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/disc-config-version.cmake
              cmake/disc_dependencies.cmake
        DESTINATION ${DISC_CMAKE_DIR})
