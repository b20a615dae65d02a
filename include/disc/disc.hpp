// The umbrella header: every public disc module except disc/io.hpp, whose depth-image reader
// links libstb (include it explicitly). Under nvcc, link disc::disc_cuda (cuBLAS for features).
#pragma once

#include <disc/cluster.hpp>
#include <disc/core.hpp>
#include <disc/eval.hpp>
#include <disc/features.hpp>
#include <disc/geometry.hpp>
#include <disc/hash.hpp>
#include <disc/map.hpp>
#include <disc/sim.hpp>
#include <disc/spatial.hpp>
#include <disc/voxel.hpp>
