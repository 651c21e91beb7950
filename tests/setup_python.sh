#!/usr/bin/env bash
# Installs the tests' Python peers (Cyclone DDS, rosbags, mcap) into .venv at the repo root.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
if [ ! -x "$root/.venv/bin/python" ]; then
  python3 -m venv "$root/.venv"
fi
stamp="$root/.venv/.requirements"
if ! cmp -s "$root/tests/requirements.txt" "$stamp"; then
  "$root/.venv/bin/pip" install --quiet --disable-pip-version-check -r "$root/tests/requirements.txt"
  cp "$root/tests/requirements.txt" "$stamp"
fi
