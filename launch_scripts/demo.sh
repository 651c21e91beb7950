#!/usr/bin/env bash
# The demo: builds the cell, starts it in a private network namespace, sends one sample order
# with `packing order`, prints what comes back, stops the cell and exits with the order's result.
#   launch_scripts/demo.sh [ITEM...]       (default: a ten-item grocery order)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${PACKING_BIN:-${CARGO_TARGET_DIR:-$root/target}/release}"
if [ -z "${PACKING_NETNS:-}" ]; then
  (cd "$root" && cargo build --release --workspace --bins)
  exec "$root/launch_scripts/netns.sh" "$0" "$@"
fi

items=("$@")
if [ ${#items[@]} -eq 0 ]; then
  items=("sugar box" "tomato soup can" "tuna fish can" "pudding box" "apple" "lemon" "orange" "plum"
    "golf ball" "toothpaste")
fi

log="$(mktemp)"
"$root/launch_scripts/cell.sh" >"$log" 2>&1 &
cell=$!
trap 'kill -TERM $cell 2>/dev/null; wait $cell 2>/dev/null; rm -f "$log"' EXIT
# Wait until the intake is up (and the planner, when there is one).
for _ in $(seq 1 1200); do  # up to a minute on a loaded machine
  grep -q "intake | INFO ready" "$log" && { [ ! -x "$bin/planner" ] || grep -q "planner | INFO ready" "$log"; } && break
  sleep 0.05
done
status=0
"$bin/packing" order --id "demo-$(date +%s)" "${items[@]}" || status=$?
echo "--- cell log ---"
cat "$log"
exit $status
