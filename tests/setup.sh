#!/usr/bin/env bash
# Installs what the tests need beside Rust: the Python peers (tests/setup_python.sh), real ROS 2
# rclpy with packing_msgs built for it (tests/setup_ros.sh) and, from
# the distribution's packages when missing, the tools the fault tests use (nftables for packet
# loss, iproute2 for the two-host test).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
missing=()
command -v nft >/dev/null 2>&1 || missing+=(nftables)
command -v ip >/dev/null 2>&1 || missing+=(iproute2)
command -v unshare >/dev/null 2>&1 || missing+=(util-linux)
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "setup: installing ${missing[*]}" >&2
    apt-get update -qq >/dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
  else
    echo "setup: the fault tests need ${missing[*]}; install them (as root: apt-get install ${missing[*]})" >&2
  fi
fi
"$root/tests/setup_python.sh"
"$root/tests/setup_ros.sh"
