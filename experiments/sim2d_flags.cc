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
DEFINE_string(range_pattern, dclipse::datasets::ToString(kDefaults.range_pattern),
              "what a ranging epoch holds: all_pairs (every robot pair, every tag pair), "
              "tag_pair_in_turn (every robot pair, one tag pair cycling), initiator_in_turn (one "
              "robot in turn ranges every other, every tag pair)");

namespace dclipse::experiments::cli {
namespace {

// Each standard-deviation flag and the field it sets.
struct StdDevFlag {
  const char* name;
  const double& value;
  double datasets::Sim2dConfig::*field;
};

const StdDevFlag kStdDevFlags[] = {
    {"gyro_std", FLAGS_gyro_std, &datasets::Sim2dConfig::gyro_std},
    {"speed_std", FLAGS_speed_std, &datasets::Sim2dConfig::speed_std},
    {"lateral_std", FLAGS_lateral_std, &datasets::Sim2dConfig::lateral_std},
    {"range_std", FLAGS_range_std, &datasets::Sim2dConfig::range_std},
    {"gps_std", FLAGS_gps_std, &datasets::Sim2dConfig::gps_std},
    {"initial_heading_std", FLAGS_initial_heading_std, &datasets::Sim2dConfig::initial_heading_std},
    {"initial_position_std", FLAGS_initial_position_std,
     &datasets::Sim2dConfig::initial_position_std},
};

}  // namespace

const std::vector<std::string>& Sim2dFlagNames() {
  // The flags this file defines, as gflags records them.
  static const std::vector<std::string> names = [] {
    std::vector<gflags::CommandLineFlagInfo> all;
    gflags::GetAllFlags(&all);
    std::vector<std::string> out;
    for (const gflags::CommandLineFlagInfo& flag : all) {
      if (flag.filename == __FILE__) out.push_back(flag.name);
    }
    return out;
  }();
  return names;
}

void ApplySim2dFlags(datasets::Sim2dConfig* config) {
  for (const StdDevFlag& flag : kStdDevFlags) RequirePositive(flag.name, flag.value);
  try {
    config->range_pattern = datasets::ParseRangePattern(FLAGS_range_pattern);
  } catch (const std::invalid_argument& e) {
    throw UsageError{Show("range_pattern", FLAGS_range_pattern) + ": " + e.what()};
  }
  for (const StdDevFlag& flag : kStdDevFlags) config->*flag.field = flag.value;
}

}  // namespace dclipse::experiments::cli
