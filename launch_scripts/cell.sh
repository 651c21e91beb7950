#!/usr/bin/env bash
# The whole packing cell in one place: which nodes run, with which parameters.
#
#   /orders -> intake -> /orders/accepted -> planner -> /packing_sequence -> arm_sim
#                                               '------ /next_object (srv) ----'
#   cell_description -> /robot_description, /cell_markers (the URDF; box, table, objects, status)
#   viz: the cell's topics -> Foxglove WebSocket at ws://127.0.0.1:8765 (nodes/viz/README.md)
#
# Demonstrations are recorded apart from the cell, by launch_scripts/record_demos.sh:
#   vr_sim -> /vr/*, /demo/* -> recorder -> bags -> packing train --bags
#
# Usage: launch_scripts/cell.sh [NAMESPACE]     e.g. launch_scripts/cell.sh /cell1
# Every log line is prefixed with its node's name; Ctrl-C (or SIGTERM) stops every node.
# Nodes whose binary is not built are skipped, and so are those named in PACKING_SKIP
# (e.g. PACKING_SKIP="viz cell_description"). Build with: cargo build --release --workspace --bins
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${PACKING_BIN:-${CARGO_TARGET_DIR:-$root/target}/release}"
namespace="${1:-/}"

# name, then extra ROS arguments
NODES=(
  "intake"
  "planner"
  "arm_sim"
  "cell_description"
  "viz"
)

pids=()
stop() {
  trap - INT TERM EXIT
  [ ${#pids[@]} -gt 0 ] && kill -TERM "${pids[@]}" 2>/dev/null || true
  wait 2>/dev/null || true
}
trap 'stop; exit 0' INT TERM
trap stop EXIT

export PACKING_LAUNCHED=1
for entry in "${NODES[@]}"; do
  read -r name extra <<<"$entry"
  if [[ " ${PACKING_SKIP:-} " == *" $name "* ]]; then
    echo "cell: $name skipped (PACKING_SKIP)" >&2
    continue
  fi
  if [ ! -x "$bin/$name" ]; then
    echo "cell: $name is not built, skipping" >&2
    continue
  fi
  params=()
  [ -f "$root/config/$name.yaml" ] && params=(--params-file "$root/config/$name.yaml")
  # shellcheck disable=SC2086
  "$bin/$name" --ros-args -r "__ns:=$namespace" "${params[@]}" $extra \
    > >(sed -u "s/^/$name | /") 2> >(sed -u "s/^/$name | /" >&2) &
  pids+=($!)
done
echo "cell: started ${#pids[@]} nodes in namespace $namespace" >&2
# Exit when any node exits (a crash should be seen), or on Ctrl-C.
wait -n "${pids[@]}" || true
echo "cell: a node exited; stopping the cell" >&2
