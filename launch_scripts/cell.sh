#!/usr/bin/env bash
# The whole packing cell in one place: which nodes run, with which parameters.
#
#   /orders -> intake -> /orders/accepted -> planner -> /packing_sequence -> arm_sim
#                                               '------ /next_object (srv) ----'|
#                                     placer ------------ /place_object (srv) -----'
#   cell_description -> /robot_description, /cell_markers (the URDF; box, table, objects, status)
#   viz: the cell's topics -> Foxglove WebSocket at ws://127.0.0.1:8765 (nodes/viz/README.md)
#
# Demonstrations are recorded apart from the cell, by launch_scripts/record_demos.sh:
#   vr_sim -> /vr/*, /demo/* -> recorder -> bags -> packing train --bags
#
# Usage: launch_scripts/cell.sh [--record DIR] [--catalog FILE] [--meshes DIR] [--secure KEYSTORE]
#                               [--param NODE NAME:=VALUE]... [NAMESPACE]
#   e.g. launch_scripts/cell.sh /cell1
#   --record DIR: the recorder writes the cell's own topics (the arm, the scene, the orders) into
#   one rosbag2 bag at DIR for the run (closed when the cell stops); Foxglove or rosbags read it.
#   --catalog FILE: every node that knows the products (intake, planner, arm_sim,
#   cell_description, placer) reads this catalog YAML instead of the built-in one.
#   --meshes DIR: the BoxED mesh folder (e.g. ../shared/boxed/meshes): arm_sim simulates the
#   objects as the meshes' convex hulls, and the placer rebuilds the box with the same hulls.
#   --secure KEYSTORE: DDS Security (SROS2): every node runs in its enclave
#   /packing_cell/<node> of KEYSTORE (`packing keystore create KEYSTORE --enclaves` makes one);
#   only participants with an identity from its CA join, each allowed only what
#   config/security/policy.xml says. Clients use the /packing_cell/client enclave.
#   --param NODE NAME:=VALUE: one ROS parameter for one node, after its params file (so it wins),
#   repeatable; e.g. --param arm_sim scene:=../shared/boxed/Dataset/p11_s1 (no spaces in VALUE).
# Every log line is prefixed with its node's name; Ctrl-C (or SIGTERM) stops every node.
# Nodes whose binary is not built are skipped, and so are those named in PACKING_SKIP
# (e.g. PACKING_SKIP="viz cell_description"). Each node gets its params file from config/, or from
# PACKING_CONFIG when set. Build with: cargo build --release --workspace --bins
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${PACKING_BIN:-${CARGO_TARGET_DIR:-$root/target}/release}"
record=""
catalog=""
meshes=""
keystore=""
declare -A node_params=()
while [ $# -gt 0 ]; do
  case "$1" in
    --record)
      [ -n "${2:-}" ] || { echo "cell: --record needs a directory" >&2; exit 2; }
      record="$2"; shift 2 ;;
    --catalog)
      [ -f "${2:-}" ] || { echo "cell: --catalog needs a catalog YAML file" >&2; exit 2; }
      catalog="$(cd "$(dirname "$2")" && pwd)/$(basename "$2")"; shift 2 ;;
    --meshes)
      [ -d "${2:-}" ] || { echo "cell: --meshes needs the BoxED mesh folder" >&2; exit 2; }
      meshes="$(cd "$2" && pwd)"; shift 2 ;;
    --secure)
      [ -f "${2:-}/public/ca.cert.pem" ] || { echo "cell: --secure needs a keystore folder (packing keystore create DIR --enclaves)" >&2; exit 2; }
      keystore="$(cd "$2" && pwd)"; shift 2 ;;
    --param)
      case " intake planner placer arm_sim cell_description viz recorder " in
        *" ${2:-} "*) ;;
        *) echo "cell: --param needs a node (intake, planner, placer, arm_sim, cell_description, viz, recorder), not '${2:-}'" >&2; exit 2 ;;
      esac
      [[ "${3:-}" == ?*:=* && "${3:-}" != *" "* ]] || { echo "cell: --param $2 needs NAME:=VALUE (no spaces), not '${3:-}'" >&2; exit 2; }
      node_params[$2]="${node_params[$2]:-} -p $3"; shift 3 ;;
    *) break ;;
  esac
done
if [ -n "$keystore" ]; then
  export ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce ROS_SECURITY_KEYSTORE="$keystore"
fi
namespace="${1:-/}"

# name, then extra ROS arguments
# arm_sim asks the placer node where each object goes (`placer:=in_process` places in arm_sim).
NODES=(
  "intake"
  "planner"
  "placer"
  "arm_sim -p placer:=service"
  "cell_description"
  "viz"
)
if [ -n "$record" ]; then
  # Absolute names with their types, so a namespaced cell records too.
  ns="${namespace%/}"
  topics=""
  for entry in tf:tf2_msgs/msg/TFMessage joint_states:sensor_msgs/msg/JointState \
    clock:rosgraph_msgs/msg/Clock robot_description:std_msgs/msg/String \
    cell_markers:visualization_msgs/msg/MarkerArray order_status:packing_msgs/msg/OrderStatus \
    packing_sequence:packing_msgs/msg/PackingSequence placements:packing_msgs/msg/PlacementResult \
    orders/accepted:packing_msgs/msg/Order; do
    topics="$topics${topics:+,}$ns/$entry"
  done
  # The recorder goes first, so it has matched the others before they publish.
  NODES=("recorder -p output:=$record -p autostart:=true -p per_scene:=false -p topics:=$topics" "${NODES[@]}")
fi

pids=()
essential=()
# Seeing the cell is optional: if viz or cell_description stops (a port in use, say), the cell
# goes on packing; any other node's exit stops the cell.
OPTIONAL=" viz cell_description "
names=()
# Each node gets STOP_GRACE_S (5) seconds after SIGTERM; one still running then is killed, by name.
stop() {
  trap - INT TERM EXIT
  [ ${#pids[@]} -gt 0 ] || return 0
  kill -TERM "${pids[@]}" 2>/dev/null || true
  local grace="${STOP_GRACE_S:-5}" k alive
  for _ in $(seq $((grace * 10))); do
    alive=0
    for k in "${!pids[@]}"; do kill -0 "${pids[$k]}" 2>/dev/null && alive=1; done
    [ "$alive" = 0 ] && break
    sleep 0.1
  done
  for k in "${!pids[@]}"; do
    if kill -0 "${pids[$k]}" 2>/dev/null; then
      echo "cell: ${names[$k]} did not stop within ${grace} s of SIGTERM; killing it" >&2
      kill -KILL "${pids[$k]}" 2>/dev/null || true
    fi
  done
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
  config="${PACKING_CONFIG:-$root/config}"
  [ -f "$config/$name.yaml" ] && params=(--params-file "$config/$name.yaml")
  case " intake planner placer arm_sim cell_description " in
    *" $name "*) [ -n "$catalog" ] && extra="$extra -p catalog:=$catalog" ;;
  esac
  case " placer arm_sim " in
    *" $name "*) [ -n "$meshes" ] && extra="$extra -p mesh_dir:=$meshes" ;;
  esac
  extra="$extra ${node_params[$name]:-}"
  [ -n "$keystore" ] && extra="$extra --enclave /packing_cell/$name"
  # shellcheck disable=SC2086
  "$bin/$name" --ros-args -r "__ns:=$namespace" "${params[@]}" $extra \
    > >(sed -u "s/^/$name | /") 2> >(sed -u "s/^/$name | /" >&2) &
  pids+=($!)
  names+=("$name")
  [[ "$OPTIONAL" == *" $name "* ]] || essential+=($!)
done
echo "cell: started ${#pids[@]} nodes in namespace $namespace" >&2
# Exit when any essential node exits (a crash should be seen), or on Ctrl-C.
wait -n "${essential[@]}" || true
echo "cell: a node exited; stopping the cell" >&2
