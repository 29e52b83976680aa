#!/bin/sh
# dclipse_sim's command line: every bad flag value is a clear error (exit 2,
# one line naming the flag and value); --flagfile works; a small run writes
# summary.json, the time series and the figures.
set -u
program="$1"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
failures=0

. "$(dirname "$0")/cli_test_lib.sh"

expect_error "--scenario=S3: expected S1, S2 or miluv_0b" --scenario=S3
expect_error "--num_robots=5" --scenario=S2 --num_robots=5
expect_error "--num_robots=1" --num_robots=1
expect_error "--trials=0: must be >= 1" --trials=0
expect_error "--estimators=centralized,foo: unknown estimator 'foo'" --estimators=centralized,foo
expect_error "'batch' is listed twice" --estimators=batch,batch
expect_error "--centralized_update=batch: unknown centralized update 'batch' (known: sequential, joint)" --centralized_update=batch
expect_error "--range_std=0: must be finite and > 0" --range_std=0
expect_error "--gps_std=-1" --gps_std=-1
expect_error "--duration_s=nan" --duration_s=nan
expect_error "--comm_rate_hz=3: must divide odometry_rate_hz" --comm_rate_hz=3
expect_error "--window_nodes=0: must be >= 1" --window_nodes=0
expect_error "--window_iterations=0: must be >= 1" --window_iterations=0
expect_error "--window_rate_hz=-5: must be finite and > 0" --window_rate_hz=-5
expect_error "--eval_rate_hz=7" --eval_rate_hz=7
expect_error "--threads=-1" --threads=-1
expect_error "--batch_gate_probability=0" --batch_gate_probability=0
expect_error "--batch_initializer_period_s=-0.1: the batch's initializer period must be finite" \
  --batch_initializer_period_s=-0.1
expect_error "--batch_initializer_period_s=nan: the batch's initializer period must be finite" \
  --batch_initializer_period_s=nan
expect_error "--range_pattern=pairs: unknown range pattern 'pairs'" --range_pattern=pairs
expect_error "--gyro_std is a sensor of the 2D scenarios" --scenario=miluv_0b --gyro_std=0.1
expect_error "--range_pattern is a sensor of the 2D scenarios" --scenario=miluv_0b \
  --range_pattern=all_pairs
expect_error "--num_robots=4: miluv_0b has 3 robots" --scenario=miluv_0b --num_robots=4
expect_error "--comm_rate_hz=-2" --scenario=miluv_0b --comm_rate_hz=-2
expect_error "unknown command line flag 'no_such_flag'" --no_such_flag=1
expect_error "--batch_memory_gib=-1: must be >= 0" --batch_memory_gib=-1
expect_error "--rmi_loss_probability=1.5: must be in [0, 1]" --rmi_loss_probability=1.5
expect_error "--consensus_loss_probability=nan: must be in [0, 1]" --consensus_loss_probability=nan
expect_error "--transport=udp: unknown transport 'udp' (known: bus, dds)" --transport=udp
expect_error "--message_delay_s=-0.01: must be >= 0" --message_delay_s=-0.01
expect_error "--message_deadline_s=0: must be finite and > 0" --message_deadline_s=0
# Lost messages are counted in summary.json.
expect_run "$dir/loss_log" "run with lost messages" --duration_s=1 --trials=1 \
  --estimators=proposed --consensus_loss_probability=0.5 --output_dir="$dir/loss" --plot=false \
  --progress=false
grep -q '"deliveries_lost": [1-9]' "$dir/loss/summary.json" || {
  echo "FAIL: summary.json counts no lost delivery"
  failures=$((failures + 1))
}
# So are late ones: every delivery delayed past a deadline far below the mean.
expect_run "$dir/late_log" "run with late messages" --duration_s=1 --trials=1 \
  --estimators=proposed --message_delay_s=1 --message_deadline_s=0.001 --output_dir="$dir/late" \
  --plot=false --progress=false
grep -q '"deliveries_lost": [1-9]' "$dir/late/summary.json" || {
  echo "FAIL: summary.json counts no late delivery"
  failures=$((failures + 1))
}
# A batch that does not fit stops before it starts; without the batch the
# same study runs.
expect_error "2 trials at a time (--threads=2) about" --duration_s=2 --trials=4 --threads=2 \
  --estimators=centralized,batch --batch_memory_gib=0.000001
expect_error "Leave batch out of --estimators" --duration_s=2 --trials=1 \
  --estimators=batch --batch_memory_gib=0.000001
expect_run "$dir/no_batch_log" "run without the batch and little memory" --duration_s=1 --trials=1 \
  --estimators=centralized --batch_memory_gib=0.000001 --output_dir="$dir/no_batch" --plot=false \
  --progress=false

# A saved configuration, with figures.
cat > "$dir/run.flags" <<FLAGS
--scenario=S1
--num_robots=3
--trials=2
--duration_s=2
--estimators=centralized,batch
--output_dir=$dir/out
--progress=false
FLAGS
expect_run "$dir/log" "run with --flagfile" --flagfile="$dir/run.flags"
expect_files "$dir/out" summary.json timeseries/centralized_obs0_tgt1.csv \
  timeseries/batch_obs0_tgt3_armse.csv figures/errors_centralized.png figures/nees_boxplot.png \
  figures/w2.png figures/armse_target2.png figures/batch_vs_filter.md
expect_grep '"schema": "dclipse.summary.v1"' "$dir/out/summary.json" "summary.json has no schema"
expect_grep '"trials": "2"' "$dir/out/summary.json" "summary.json does not record the flag values"
expect_grep "batch vs filter" "$dir/log" "no batch-vs-filter table printed"
# The paper profile, as the README runs it, recorded in summary.json.
profile="$(dirname "$0")/../../experiments/profiles/paper.flags"
pattern=$(sed -n 's/^--range_pattern=//p' "$profile")
expect_run "$dir/paper_log" "run with the paper profile" --flagfile="$profile" --trials=1 \
  --duration_s=1 --estimators=proposed --output_dir="$dir/paper" --plot=false --progress=false
expect_grep "\"range_pattern\": \"$pattern\"" "$dir/paper/summary.json" \
  "summary.json does not record the profile's range pattern"
# Trial 0's per-robot streams, 2D and 3D, and a directory that cannot be made.
expect_run "$dir/streams_log" "run writing robot streams" --duration_s=1 --trials=1 \
  --estimators=centralized --write_robot_streams="$dir/streams" --output_dir="$dir/streams_run" \
  --plot=false --progress=false
expect_files "$dir/streams" robot_1.stream robot_2.stream robot_3.stream
expect_grep "dclipse.robot_stream.v1" "$dir/streams/robot_2.stream" "robot 2's stream has no header"
expect_grep "model 1 planar_unicycle" "$dir/streams/robot_1.stream" "no planar model in S1's stream"
expect_run "$dir/streams3d_log" "3D run writing robot streams" --scenario=miluv_0b \
  --duration_s=1 --trials=1 --estimators=centralized --write_robot_streams="$dir/streams3d" \
  --output_dir="$dir/streams3d_run" --plot=false --progress=false
expect_files "$dir/streams3d" robot_1.stream robot_2.stream robot_3.stream
expect_grep "range_to_anchor SE23" "$dir/streams3d/robot_2.stream" "no anchor range in robot 2's"
expect_error "--write_robot_streams=$dir/streams/robot_1.stream/x: " --duration_s=1 --trials=1 \
  --estimators=centralized --write_robot_streams="$dir/streams/robot_1.stream/x"
echo "$failures failure(s)"
[ "$failures" -eq 0 ]
