#!/usr/bin/env bash
# The test command: Python peers, every binary, then every test (unit and end-to-end).
# End-to-end tests put themselves in private network namespaces (see tests/src/lib.rs).
set -euo pipefail
cd "$(dirname "$0")/.."
tests/setup_python.sh
cargo build --release --workspace --bins
cargo test --release --workspace "$@"
