#!/usr/bin/env bash
# Records demonstrations: the VR stream simulator replays BoxED scenes and the recorder writes
# one rosbag2 (MCAP) bag per scene into OUT_DIR/<scene>/. Both run in a private network
# namespace (DDS stays inside it). Exits 0 when every replayed scene's bag is written.
#
#   launch_scripts/record_demos.sh [--secure KEYSTORE] OUT_DIR [SCENE...]
#   (scenes like p10_s1; default: all. --secure: both in their enclaves of KEYSTORE, as in
#   launch_scripts/cell.sh --secure)
#
# Environment: BOXED_DATASET (the dataset folder; default ../shared/boxed/Dataset beside the
# workspace), RATE (max = as fast as possible, the default; 1 = real time; 10 = ten times
# faster), PACKING_BIN (where the binaries are; default target/release).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
if [ $# -lt 1 ]; then
  echo "usage: $0 OUT_DIR [SCENE...]" >&2
  exit 2
fi

if [ -z "${PACKING_NETNS:-}" ]; then
  exec "$root/launch_scripts/netns.sh" "$0" "$@"
fi

secure=()
if [ "$1" = "--secure" ]; then
  [ -f "${2:-}/public/ca.cert.pem" ] || { echo "record_demos: --secure needs a keystore folder (packing keystore create DIR --enclaves)" >&2; exit 2; }
  export ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce ROS_SECURITY_KEYSTORE="$(cd "$2" && pwd)"
  secure=(--enclave)
  shift 2
fi
out="${1:?usage: record_demos.sh [--secure KEYSTORE] OUT_DIR [SCENE...]}"
shift
bin="${PACKING_BIN:-${CARGO_TARGET_DIR:-$root/target}/release}"
dataset="${BOXED_DATASET:-$root/../shared/boxed/Dataset}"
rate="${RATE:-max}"
scenes="$*"
for b in vr_sim recorder; do
  [ -x "$bin/$b" ] || { echo "$bin/$b is not built: cargo build --release --workspace --bins" >&2; exit 1; }
done
[ -d "$dataset" ] || { echo "no dataset at $dataset: set BOXED_DATASET" >&2; exit 1; }
mkdir -p "$out"

"$bin/recorder" --ros-args ${secure[@]:+"${secure[@]}" /packing_cell/recorder} -p output:="$out" -p per_scene:=true -p autostart:=true &
recorder=$!
trap 'kill "$recorder" 2>/dev/null || true' EXIT
# The recorder publishes recorder/status once recording; vr_sim waits for it and for every
# stream to match, then paces itself on the recorder's acknowledgements.
status=0
"$bin/vr_sim" --ros-args ${secure[@]:+"${secure[@]}" /packing_cell/vr_sim} -p dataset:="$dataset" -p scenes:="$scenes" -p rate:="$rate" \
  -p wait_for_recorder:=true -p scene_gap:=0.5 || status=$?
kill -TERM "$recorder"
wait "$recorder" || status=$?
trap - EXIT
if [ "$status" -ne 0 ]; then
  echo "record_demos: failed ($status)" >&2
  exit "$status"
fi
count=$(find "$out" -mindepth 2 -maxdepth 2 -name metadata.yaml | wc -l)
echo "record_demos: $count bags in $out"
