#!/usr/bin/env bash
# Installs what building the cell needs beside Rust, from the distribution's packages when
# missing: OpenSSL's headers and pkg-config (DDS Security links the system OpenSSL).
# demo.sh and tests/run.sh run it first; run it yourself before a plain `cargo build`.
set -euo pipefail
missing=()
command -v pkg-config >/dev/null 2>&1 || missing+=(pkg-config)
if ! pkg-config --exists openssl 2>/dev/null; then missing+=(libssl-dev); fi
[ ${#missing[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "setup: installing ${missing[*]}" >&2
  apt-get update -qq >/dev/null
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
elif command -v sudo >/dev/null 2>&1 && command -v apt-get >/dev/null 2>&1; then
  echo "setup: installing ${missing[*]} (sudo)" >&2
  sudo apt-get update -qq >/dev/null
  sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
else
  echo "setup: building needs ${missing[*]} (OpenSSL headers for DDS Security); install them" >&2
  exit 1
fi
