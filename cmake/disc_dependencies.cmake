# Finds what disc::disc needs: Eigen, OpenMP and CCCL (Thrust, CUB, libcu++). Used by the build
# and, installed beside disc-config.cmake, by consumers of the installed package.
include(CMakeFindDependencyMacro)
find_dependency(Eigen3 3.3 NO_MODULE)
find_dependency(OpenMP COMPONENTS CXX)
# Programs linked by nvcc also get cuBLAS (the GEMMs of the feature ranking).
if(CMAKE_CUDA_COMPILER)
  find_dependency(CUDAToolkit)
endif()

# CCCL: the CUDA toolkit's copy (include/cccl since CUDA 13) is preferred, so host and CUDA
# translation units of one program see the same Thrust; Debian's libthrust-dev serves a machine
# without a toolkit. nvcc brings its own copy, so the path is added for host compilers only.
if(NOT TARGET disc::cccl)
  set(_disc_cccl_hints)
  if(CUDAToolkit_INCLUDE_DIRS)
    list(APPEND _disc_cccl_hints ${CUDAToolkit_INCLUDE_DIRS})
  endif()
  if(DEFINED ENV{CUDA_PATH})
    list(APPEND _disc_cccl_hints $ENV{CUDA_PATH}/include)
  endif()
  find_path(DISC_CCCL_INCLUDE_DIR thrust/version.h
    HINTS ${_disc_cccl_hints}
    PATHS /usr/local/cuda/include /usr/include
    PATH_SUFFIXES cccl ""
    DOC "Directory holding thrust/, cub/ and (optionally) cuda/ of CCCL")
  if(NOT DISC_CCCL_INCLUDE_DIR)
    message(FATAL_ERROR "disc: Thrust/CUB headers not found. Install the CUDA toolkit (CCCL) or "
                        "Debian's libthrust-dev and libcub-dev, or set DISC_CCCL_INCLUDE_DIR.")
  endif()
  add_library(disc::cccl INTERFACE IMPORTED)
  set_target_properties(disc::cccl PROPERTIES
    INTERFACE_SYSTEM_INCLUDE_DIRECTORIES "$<$<NOT:$<COMPILE_LANGUAGE:CUDA>>:${DISC_CCCL_INCLUDE_DIR}>"
    INTERFACE_INCLUDE_DIRECTORIES "$<$<NOT:$<COMPILE_LANGUAGE:CUDA>>:${DISC_CCCL_INCLUDE_DIR}>")
endif()
