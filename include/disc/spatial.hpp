// disc spatial: axis-aligned boxes and the LBVH broad phase (build, refit, overlap, self-overlap
// and k-nearest queries, device-callable traversal).
#pragma once

#include <disc/spatial/aabb.hpp>
#include <disc/spatial/lbvh.hpp>
