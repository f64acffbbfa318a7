// platform/pipeline/sim_setup.hpp: filter and reflector-extraction settings that match a
// simulated world's robot and scanner (used by `sim`, `modbus-serve` and the tests).
#pragma once

#include "estimator/config.hpp"
#include "estimator/reflector_extraction.hpp"
#include "sim/simulator.hpp"

namespace poleslam::pipeline {

/// Filter defaults with the world's wheel radius, track width, scanner mount, range and field.
estimator::FilterConfig filter_config_for_world(const sim::WorldConfig& world);
/// Extraction with the world's scanner range and pole radius (observations in the scanner frame).
estimator::ReflectorConfig reflector_config_for_world(const sim::WorldConfig& world);

}  // namespace poleslam::pipeline
