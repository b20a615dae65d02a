// disc features: patch grids, distinctiveness, mask pooling, view quality, the feature bank with
// its fusion rules, and open-vocabulary ranking.
#pragma once

#include <disc/features/coverage.hpp>
#include <disc/features/distinctiveness.hpp>
#include <disc/features/feature_bank.hpp>
#include <disc/features/fusion.hpp>
#include <disc/features/half.hpp>
#include <disc/features/mask_pooling.hpp>
#include <disc/features/patch_grid.hpp>
#include <disc/features/ranking.hpp>
#include <disc/features/similarity_map.hpp>
#include <disc/features/view_quality.hpp>
