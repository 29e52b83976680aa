#!/bin/bash
# Two robots in separate network namespaces joined by a veth pair, talking
# DDS across it (issue 15's optional test): S1 with N = 2, 10 s, real time at
# 4x, each robot in its own namespace with a Cyclone configuration on its
# end of the pair (no loopback, no multicast, the other end its one peer).
# Every robot's estimates must score as the in-process run does, with the
# same messages. It needs root and `ip netns` (CAP_SYS_ADMIN, CAP_NET_ADMIN);
# where the machine does not allow them it says so and exits 77, which ctest
# reports as skipped.
#
#   robot_netns_test.sh <build_dir> <repo>
set -u
build_dir="$1"
repo="$2"
python="${PYTHON:-python3}"
tag="dcl$$"  # interface names: at most 15 characters
dir="$(mktemp -d)"
cleanup() {
  ip netns del "${tag}_1" 2> /dev/null
  ip netns del "${tag}_2" 2> /dev/null
  rm -rf "$dir"
}
trap cleanup EXIT
if ! ip netns add "${tag}_1" 2> "$dir/netns.err"; then
  echo "SKIP: this machine does not allow network namespaces ($(cat "$dir/netns.err"))"
  exit 77
fi
ip netns add "${tag}_2" || exit 1
ip link add "${tag}a" type veth peer name "${tag}b" || exit 1
for k in 1 2; do
  end=$([ "$k" = 1 ] && echo a || echo b)
  other=$((3 - k))
  ip link set "${tag}${end}" netns "${tag}_$k" || exit 1
  ip -n "${tag}_$k" addr add "10.77.0.$k/24" dev "${tag}${end}" || exit 1
  ip -n "${tag}_$k" link set "${tag}${end}" up || exit 1
  # Packets to the namespace's own address go through its loopback device:
  # Cyclone wakes its receive threads at shutdown that way.
  ip -n "${tag}_$k" link set lo up || exit 1
  cat > "$dir/robot_$k.xml" <<XML
<?xml version="1.0" encoding="UTF-8" ?>
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface address="10.77.0.$k"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <Peers><Peer address="10.77.0.$other"/></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
XML
done

if ! "$repo/scripts/run_robots.sh" --build_dir="$build_dir" --output_dir="$dir/run" \
    --num_robots=2 --duration_s=10 --clock=real_time --real_time_factor=4 \
    --robot_flags=--message_deadline_s=2 \
    --robot_wrapper="ip netns exec ${tag}_{k} env CYCLONEDDS_URI=file://$dir/robot_{k}.xml"; then
  echo "FAIL: the launcher failed"
  tail -n 5 "$dir"/run/logs/*.log
  exit 1
fi
# Each robot's samples crossed the pair: its end received data.
for k in 1 2; do
  end=$([ "$k" = 1 ] && echo a || echo b)
  received=$(ip -n "${tag}_$k" -s link show dev "${tag}${end}" | awk '/RX:/ { getline; print $1 }')
  if [ "${received:-0}" -lt 10000 ]; then
    echo "FAIL: robot $k's end of the pair received ${received:-no} bytes"
    exit 1
  fi
  echo "robot $k's end of the veth pair received $received bytes"
done
"$python" - "$dir/run/summary.json" "$dir/run/sim/summary.json" <<'EOF'
import json
import sys

robots, in_process = ({(e["observer"], e["target"]): e
                       for e in json.load(open(path))["estimators"][0]["estimates"]}
                      for path in sys.argv[1:])
sums = [json.load(open(path))["estimators"][0] for path in sys.argv[1:]]
failures = [key for key in ("messages", "bytes", "exchanges") if sums[0][key] != sums[1][key]]
failures += [f"{pair}: {key}" for pair, e in in_process.items()
             for key in ("nees", "position_armse_m") if robots.get(pair, {}).get(key) != e[key]]
if failures or not in_process or sums[0]["deliveries_lost"] != 0:
    print("FAIL: the robots across the veth pair differ from the in-process run:", failures,
          "lost", sums[0]["deliveries_lost"])
    sys.exit(1)
print(f"the two robots across the veth pair: {len(in_process)} pairs, {sums[0]['messages']} "
      "messages, as in process")
EOF
