// Compiler and backend configuration shared by every disc header.
#pragma once

#if __cplusplus < 202002L
#error "disc needs C++20: -std=c++20 (with nvcc: CMAKE_CUDA_STANDARD 20 or -std=c++20)"
#endif

#define DISC_VERSION_MAJOR 0
#define DISC_VERSION_MINOR 1
#define DISC_VERSION_PATCH 0

// nvcc compiles every disc algorithm for both sides, so functors and views are marked for both;
// under a plain host compiler the marks vanish and the same source builds with g++.
#if defined(__CUDACC__)
#define DISC_HD __host__ __device__
#define DISC_DEVICE __device__
#define DISC_HAS_CUDA 1
#else
#define DISC_HD
#define DISC_DEVICE
#define DISC_HAS_CUDA 0
#endif

// Thrust's "device" system defaults to CUDA, whose headers a plain g++ build does not have. disc
// only ever names the OpenMP and CUDA systems explicitly, so a host-only build points the default
// at OpenMP before any Thrust header is seen.
#if !defined(__CUDACC__) && !defined(THRUST_DEVICE_SYSTEM)
#define THRUST_DEVICE_SYSTEM THRUST_DEVICE_SYSTEM_OMP
#endif
