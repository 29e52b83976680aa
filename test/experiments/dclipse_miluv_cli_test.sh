#!/bin/sh
# dclipse_miluv's command line: bad flag values and bad data are clear errors
# (exit 2, naming the flag and value, or the file, line and column); without
# --miluv_root it writes a synthetic experiment in MILUV's layout and runs on
# it, with the paper's figures; the written root can be read back.
set -u
program="$1"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
failures=0
. "$(dirname "$0")/cli_test_lib.sh"

expect_error "--consensus_rate_hz=0: must be finite and > 0" --consensus_rate_hz=0
expect_error "--eval_rate_hz=-1" --eval_rate_hz=-1
expect_error "--start_s=-1: must be >= 0" --start_s=-1
expect_error "--omega=2" --omega=2
expect_error "--estimators=foo: unknown estimator 'foo'" --estimators=foo
mkdir -p "$dir/empty"
expect_error "config/experiments.csv" --miluv_root="$dir/empty"

# A synthetic experiment, every estimator, with figures.
expect_run "$dir/log" "synthetic run" --duration_s=4 --consensus_rate_hz=2 \
  --output_dir="$dir/out" --progress=false
expect_grep "wrote a synthetic experiment" "$dir/log" \
  "the run does not say that its data are synthetic"
expect_grep '"w2_mean"' "$dir/out/summary.json" \
  "summary.json has no W2 to the centralized estimate"
root="$dir/out/synthetic_miluv"
expect_files "$dir/out" summary.json timeseries/proposed_obs2_tgt1.csv \
  figures/passive_target1.png figures/w2_observer3.png figures/nees_boxplot.png \
  synthetic_miluv/config/experiments.csv synthetic_miluv/config/uwb/anchors.yaml \
  synthetic_miluv/data/default_3_random_0b/ifo001/imu_px4.csv \
  synthetic_miluv/data/default_3_random_0b/ifo003/uwb_range.csv

# The written root, read as a downloaded data set.
expect_error "nope" --miluv_root="$root" --experiment=nope
expect_error "--start_s=100" --miluv_root="$root" --start_s=100
cp -r "$root" "$dir/bad"
height="$dir/bad/data/default_3_random_0b/ifo002/height.csv"
sed -i '3s/^\([^,]*\),.*/\1,oops/' "$height"
expect_error "ifo002/height.csv:3" --miluv_root="$dir/bad" --estimators=centralized
expect_run "$dir/log2" "run on the written root" --miluv_root="$root" --estimators=centralized \
  --plot=false --progress=false --output_dir="$dir/again"
echo "$failures failure(s)"
[ "$failures" -eq 0 ]
