// disc sim: seeded synthetic multi-story scenes, their ray-cast depth / instance / class images
// with an optional sensor-noise model, exploring camera trajectories, and simulated segmenter /
// CLIP / DINO models, and ray-cast coverage of a trajectory (for tests, benchmarks and the demo;
// no real data or networks needed).
#pragma once

#include <disc/sim/classes.hpp>
#include <disc/sim/coverage.hpp>
#include <disc/sim/models.hpp>
#include <disc/sim/noise.hpp>
#include <disc/sim/render.hpp>
#include <disc/sim/scene.hpp>
#include <disc/sim/scene_types.hpp>
#include <disc/sim/trajectory.hpp>
