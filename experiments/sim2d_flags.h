// The 2D scenarios' sensor flags and the one way from them to a
// datasets::Sim2dConfig, shared by dclipse_sim and by the tests that run a
// profile: a gflags flagfile of these flags (experiments/profiles/*.flags,
// `dclipse_sim --flagfile=experiments/profiles/paper.flags`).
//
// Flags (defaults: Sim2dConfig's):
//   --gyro_std, --speed_std, --lateral_std, --range_std, --gps_std,
//   --initial_heading_std, --initial_position_std, --range_pattern (all_pairs, tag_pair_in_turn,
//   initiator_in_turn).
#ifndef DCLIPSE_EXPERIMENTS_SIM2D_FLAGS_H_
#define DCLIPSE_EXPERIMENTS_SIM2D_FLAGS_H_

#include <string>
#include <vector>

#include "datasets/sim2d.h"

namespace dclipse::experiments::cli {

// The flags above, by name: the 3D scenario rejects them when set.
const std::vector<std::string>& Sim2dFlagNames();

// Copies the flags into `config`; throws UsageError naming the flag and its
// value for a non-positive standard deviation (the estimators' noise models
// must be positive definite) or an unknown range pattern.
void ApplySim2dFlags(datasets::Sim2dConfig* config);

}  // namespace dclipse::experiments::cli

#endif  // DCLIPSE_EXPERIMENTS_SIM2D_FLAGS_H_
