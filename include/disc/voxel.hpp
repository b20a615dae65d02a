// disc voxel: packed voxel keys and voxelization.
#pragma once

#include <disc/voxel/voxel_key.hpp>
#include <disc/voxel/voxelize.hpp>
