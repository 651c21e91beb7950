#!/usr/bin/env bash
# The demo: builds the cell, starts it in a private network namespace, sends one sample order
# with `packing order`, prints what comes back, stops the cell and exits with the order's result.
#   launch_scripts/demo.sh [--secure] [ITEM...]       (default: a ten-item grocery order)
#   --secure: DDS Security: a fresh keystore, every node in its enclave, the order sent from the
#   client enclave (launch_scripts/cell.sh --secure).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${PACKING_BIN:-${CARGO_TARGET_DIR:-$root/target}/release}"
if [ -z "${PACKING_NETNS:-}" ]; then
  "$root/launch_scripts/setup.sh"
  (cd "$root" && cargo build --release --workspace --bins)
  exec "$root/launch_scripts/netns.sh" "$0" "$@"
fi

cell_args=()
secure=""
if [ "${1:-}" = "--secure" ]; then
  shift
  secure="$(mktemp -d)"
  "$bin/packing" keystore create "$secure/keystore" --enclaves >/dev/null
  cell_args=(--secure "$secure/keystore")
fi
items=("$@")
if [ ${#items[@]} -eq 0 ]; then
  items=("sugar box" "tomato soup can" "tuna fish can" "pudding box" "apple" "lemon" "orange" "plum"
    "golf ball" "toothpaste")
fi

log="$(mktemp)"
"$root/launch_scripts/cell.sh" "${cell_args[@]}" >"$log" 2>&1 &
cell=$!
trap 'kill -TERM $cell 2>/dev/null; wait $cell 2>/dev/null; rm -rf "$log" $secure' EXIT
# Wait until the intake is up (and the planner, when there is one).
for _ in $(seq 1 1200); do  # up to a minute on a loaded machine
  grep -q "intake | INFO ready" "$log" && { [ ! -x "$bin/planner" ] || grep -q "planner | INFO ready" "$log"; } && break
  sleep 0.05
done
status=0
if [ -n "$secure" ]; then
  export ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce ROS_SECURITY_KEYSTORE="$secure/keystore"
fi
"$bin/packing" order --id "demo-$(date +%s)" "${items[@]}" || status=$?
echo "--- cell log ---"
cat "$log"
exit $status
