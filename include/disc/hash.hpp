// disc hash: the open-addressing hash map and its device-side ref.
#pragma once

#include <disc/hash/hash_function.hpp>
#include <disc/hash/hash_map.hpp>
#include <disc/hash/hash_map_ref.hpp>
#include <disc/hash/probing.hpp>
