#pragma once
// The HDF5 back end of the configuration layer (docs/results_format.md §4): every key of
// a run's configuration written as a run-group attribute named "section.key", and read
// back through the same keys and checks, so that a stored run reloads as the Scenario
// that made it.

#include <string>

#include "quadsim/config/value.hpp"
#include "quadsim/engine/scenario.hpp"
#include "quadsim/io/hdf5_file.hpp"

namespace quadsim::config {

// Every key of the scenario's configuration (the written ones, engine/scenario_keys.hpp),
// as attributes named "section.key"; metrics.window as the window in effect (its default,
// empty, as [t_final / 2, t_final]).
Attributes scenario_attributes(const Scenario& scenario);

// The scenario of a stored run from its "section.key" attributes: every key and alias
// (a file written before a key existed has the alias, or neither: the key keeps its
// default). Throws ResultsFileError naming the file, group and attribute for a value the
// key does not accept.
Scenario scenario_from_attributes(const Hdf5Reader& file, const std::string& group);

}  // namespace quadsim::config
