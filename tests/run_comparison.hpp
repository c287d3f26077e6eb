#pragma once
// Bitwise comparison of two runs' recorded data, for the tests of files and streaming.

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "quadsim/engine/simulation.hpp"

namespace quadsim::testing {

inline bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

inline void expect_same_table(const Table& expected, const Table& actual, const std::string& name) {
  SCOPED_TRACE(name);
  EXPECT_EQ(actual.columns, expected.columns);
  EXPECT_EQ(actual.units, expected.units);
  EXPECT_EQ(actual.rows(), expected.rows());
  EXPECT_TRUE(same_bits(actual.data, expected.data));
}

// Every dataset of the two runs, bit for bit: times, tables, accepted steps, events;
// then the status and the step and evaluation counts.
inline void expect_same_recordings(const RunResult& expected, const RunResult& actual) {
  EXPECT_TRUE(same_bits(actual.t, expected.t));
  expect_same_table(expected.state, actual.state, "state");
  expect_same_table(expected.aux_state, actual.aux_state, "aux_state");
  expect_same_table(expected.control, actual.control, "control");
  expect_same_table(expected.surface, actual.surface, "surface");
  expect_same_table(expected.gain, actual.gain, "gain");
  expect_same_table(expected.reference, actual.reference, "reference");
  EXPECT_TRUE(same_bits(actual.step_t, expected.step_t));
  expect_same_table(expected.step_control, actual.step_control, "steps/control");
  expect_same_table(expected.step_surface, actual.step_surface, "steps/surface");
  ASSERT_EQ(actual.events.size(), expected.events.size());
  for (std::size_t i = 0; i < actual.events.size(); ++i) {
    EXPECT_EQ(actual.events[i].t, expected.events[i].t);
    EXPECT_EQ(actual.events[i].surface, expected.events[i].surface);
    EXPECT_EQ(actual.events[i].kind, expected.events[i].kind);
  }
  EXPECT_EQ(actual.status.code, expected.status.code);
  EXPECT_EQ(actual.status.t_reached, expected.status.t_reached);
  EXPECT_EQ(actual.stats.steps, expected.stats.steps);
  EXPECT_EQ(actual.stats.rejected_steps, expected.stats.rejected_steps);
  EXPECT_EQ(actual.stats.rhs_evals, expected.stats.rhs_evals);
}

}  // namespace quadsim::testing
