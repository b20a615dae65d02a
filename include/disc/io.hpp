// disc io: point files (PLY, XYZ), binary PLY output, depth and colour images, NPY arrays,
// trajectories, dataset readers and the inference-output layout (host-side; links libstb).
#pragma once

#include <disc/io/color_image.hpp>
#include <disc/io/dataset.hpp>
#include <disc/io/datasets/inference.hpp>
#include <disc/io/depth_image.hpp>
#include <disc/io/npy.hpp>
#include <disc/io/point_cloud.hpp>
#include <disc/io/trajectory.hpp>
