#include "experiments/sim2d_flags.h"

#include <stdexcept>

#include <gflags/gflags.h>

#include "experiments/cli.h"

namespace {

const dclipse::datasets::Sim2dConfig kDefaults;

}  // namespace

DEFINE_double(gyro_std, kDefaults.gyro_std, "gyroscope noise std per sample, rad/s");
DEFINE_double(speed_std, kDefaults.speed_std, "wheel-odometry speed noise std per sample, m/s");
DEFINE_double(lateral_std, kDefaults.lateral_std, "true lateral slip std per sample, m/s");
DEFINE_double(range_std, kDefaults.range_std, "UWB range noise std, m");
DEFINE_double(gps_std, kDefaults.gps_std, "GPS position noise std per axis, m");
DEFINE_double(initial_heading_std, kDefaults.initial_heading_std,
              "initial belief heading std, rad");
DEFINE_double(initial_position_std, kDefaults.initial_position_std,
              "initial belief position std per axis, m");
DEFINE_string(range_pattern, dclipse::datasets::RangePatternName(kDefaults.range_pattern),
              "what a ranging epoch holds: all_pairs (every robot pair, every tag pair), "
              "tag_pair_in_turn (every robot pair, one tag pair cycling), initiator_in_turn (one "
              "robot in turn ranges every other, every tag pair)");

namespace dclipse::experiments::cli {

const std::vector<std::string>& Sim2dFlagNames() {
  static const std::vector<std::string> names = {
      "gyro_std", "speed_std",           "lateral_std",          "range_std",
      "gps_std",  "initial_heading_std", "initial_position_std", "range_pattern"};
  return names;
}

void ApplySim2dFlags(datasets::Sim2dConfig* config) {
  RequirePositive("gyro_std", FLAGS_gyro_std);
  RequirePositive("speed_std", FLAGS_speed_std);
  RequirePositive("lateral_std", FLAGS_lateral_std);
  RequirePositive("range_std", FLAGS_range_std);
  RequirePositive("gps_std", FLAGS_gps_std);
  RequirePositive("initial_heading_std", FLAGS_initial_heading_std);
  RequirePositive("initial_position_std", FLAGS_initial_position_std);
  try {
    config->range_pattern = datasets::ParseRangePattern(FLAGS_range_pattern);
  } catch (const std::invalid_argument& e) {
    throw UsageError{Show("range_pattern", FLAGS_range_pattern) + ": " + e.what()};
  }
  config->gyro_std = FLAGS_gyro_std;
  config->speed_std = FLAGS_speed_std;
  config->lateral_std = FLAGS_lateral_std;
  config->range_std = FLAGS_range_std;
  config->gps_std = FLAGS_gps_std;
  config->initial_heading_std = FLAGS_initial_heading_std;
  config->initial_position_std = FLAGS_initial_position_std;
}

}  // namespace dclipse::experiments::cli
