#!/usr/bin/env bash
# Runs a command in a private network namespace with only loopback up (multicast on), so DDS
# discovery works and no traffic leaves the machine:  launch_scripts/netns.sh COMMAND [ARGS...]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="${PACKING_BIN:-${CARGO_TARGET_DIR:-$root/target}/release}"
if [ -z "${PACKING_NETNS:-}" ]; then
  flags=-rn
  [ "$(id -u)" = 0 ] && flags=-n
  PACKING_NETNS=1 exec unshare "$flags" "$0" "$@"
fi
"$bin/packing" loopback-up
exec "$@"
