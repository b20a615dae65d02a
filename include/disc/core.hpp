// disc core: execution policies, buffers, views and the bulk primitives.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/atomic.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/config.hpp>
#include <disc/core/copy.hpp>
#include <disc/core/error.hpp>
#include <disc/core/execution.hpp>
#include <disc/core/functional.hpp>
#include <disc/core/fused.hpp>
#include <disc/core/memory_resource.hpp>
#include <disc/core/numeric.hpp>
#include <disc/core/sort.hpp>
#include <disc/core/vec.hpp>
#include <disc/core/view.hpp>
