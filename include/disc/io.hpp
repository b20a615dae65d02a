// disc io: point files (PLY, XYZ), binary PLY output, depth PNGs and trajectories (host-side).
#pragma once

#include <disc/io/depth_image.hpp>
#include <disc/io/point_cloud.hpp>
#include <disc/io/trajectory.hpp>
