// disc map: the instance map, the front end composed, the DISC mapper, queries, persistence.
#pragma once

#include <disc/map/adjacency.hpp>
#include <disc/map/frontend.hpp>
#include <disc/map/instance_map.hpp>
#include <disc/map/mapper.hpp>
#include <disc/map/mapper_config.hpp>
#include <disc/map/query.hpp>
#include <disc/map/relations.hpp>
#include <disc/map/serialize.hpp>
#include <disc/map/voxel_index.hpp>
