// The umbrella header: every public disc module.
#pragma once

#include <disc/core.hpp>
