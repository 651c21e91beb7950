#!/usr/bin/env bash
# The figures of nodes/viz/README.md: an order's wall time without viz, with viz and no client,
# and with viz and a Foxglove client subscribed to every topic; and, in the last case, the
# bridge's latency from DDS in to a decoded WebSocket message (the Python client of the tests).
# Runs in a private network namespace.   nodes/viz/measure.sh [ROUNDS]   (default 3)
# MEASURE_PACING=realtime: the arm in simulated time that follows the wall clock (as a real arm),
# instead of as fast as it can (the default, where every process competes for the CPU).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
bin="${PACKING_BIN:-${CARGO_TARGET_DIR:-$root/target}/release}"
if [ -z "${PACKING_NETNS:-}" ]; then
  exec "$root/launch_scripts/netns.sh" "$0" "$@"
fi
cd "$root"
rounds="${1:-3}"
items=("sugar box" "tomato soup can" "tuna fish can" "pudding box" "apple" "lemon" "orange" "plum"
  "golf ball" "toothpaste")
topics=()
for t in /joint_states /tf /clock /robot_description /cell_markers /order_status /packing_sequence \
  /placements /orders/accepted; do
  topics+=(--topic "$t")
done
work="$(mktemp -d)"
order=0
mkdir -p "$work/config"
cp "$root"/config/*.yaml "$work/config/"
printf 'arm_sim:\n  ros__parameters:\n    pacing: %s\n' "${MEASURE_PACING:-fast}" >"$work/config/arm_sim.yaml"
export PACKING_CONFIG="$work/config"
trap 'rm -rf "$work"' EXIT

wait_for() { # log, text
  for _ in $(seq 1 600); do grep -q "$2" "$1" && return 0; sleep 0.05; done
  echo "measure: no '$2' in the cell log" >&2; cat "$1" >&2; return 1
}

run() { # label, nodes to skip, with a client (0/1)
  local label="$1" skip="$2" client="$3" log="$work/cell.log" times=()
  HOME="$work/home" PACKING_SKIP="$skip" "$root/launch_scripts/cell.sh" >"$log" 2>&1 &
  local cell=$!
  wait_for "$log" "arm_sim | INFO ready"
  wait_for "$log" "planner | INFO ready"
  [ -z "$skip" ] && wait_for "$log" "viz | INFO ready"
  local pid=""
  if [ "$client" = 1 ]; then
    "$root/.venv/bin/python" "$root/tests/python/foxglove_client.py" ws://127.0.0.1:8765 \
      "$work/client.json" "${topics[@]}" --until-state 255 --timeout 3600 2>"$work/client.log" &
    pid=$!
    wait_for "$work/client.log" subscribed
  fi
  for i in $(seq 1 "$rounds"); do
    local t0 t1
    t0=$(date +%s.%N)
    order=$((order + 1))
    "$bin/packing" order --timeout 600 --id "measure-$order" "${items[@]}" >/dev/null
    t1=$(date +%s.%N)
    times+=("$(echo "$t1 - $t0" | bc)")
  done
  local cpu="" ticks
  ticks=$(getconf CLK_TCK)
  for child in $(ps --ppid "$cell" -o pid=); do
    # CPU time each optional node used over the whole run (utime + stime from /proc).
    local comm
    comm=$(cat "/proc/$child/comm" 2>/dev/null || true)
    case "$comm" in
      viz | cell_descriptio*)
        cpu="$cpu $(awk -v t="$ticks" -v n="$comm" '{printf "%s %.2f s CPU", n, ($14 + $15) / t}' \
          "/proc/$child/stat"),"
        ;;
    esac
  done
  if [ -n "$pid" ]; then
    kill -TERM "$pid"; wait "$pid" || true
  fi
  kill -TERM "$cell"; wait "$cell" || true
  echo "$label: order wall time (s): ${times[*]}${cpu:+ (}${cpu%,}${cpu:+ over the run)}"
  if [ "$client" = 1 ]; then
    "$root/.venv/bin/python" - "$work/client.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
for topic in ['/joint_states', '/tf']:
    ns = sorted(r['topics'][topic]['latency_ns'])
    at = lambda q: ns[round((len(ns) - 1) * q)] / 1e6
    print(f"  {topic}: {len(ns)} messages, DDS in -> WebSocket decoded p50 {at(0.5):.2f} ms, "
          f"p99 {at(0.99):.2f} ms, max {ns[-1] / 1e6:.1f} ms")
PY
  fi
}

run "without viz" "viz cell_description" 0
[ -n "${MEASURE_ALL:-}" ] && run "cell_description only" "viz" 0
[ -n "${MEASURE_ALL:-}" ] && run "viz only (no cell_description), no client" "cell_description" 0
run "with viz, no client" "" 0
run "with viz and a Foxglove client on every topic" "" 1
