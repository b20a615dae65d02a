// disc cluster: exact DBSCAN over many segments per call.
#pragma once

#include <disc/cluster/dbscan.hpp>
