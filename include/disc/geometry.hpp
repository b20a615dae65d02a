// disc geometry: the per-frame front end (camera and frame inputs, mask statistics and filters,
// back-projection into per-segment world points, and normals).
#pragma once

#include <disc/geometry/backproject.hpp>
#include <disc/geometry/camera.hpp>
#include <disc/geometry/depth_segments.hpp>
#include <disc/geometry/frame.hpp>
#include <disc/geometry/mask_filter.hpp>
#include <disc/geometry/normals.hpp>
#include <disc/geometry/segment_voxels.hpp>
