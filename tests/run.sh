#!/usr/bin/env bash
# The test command: the READMEs' figures, style and lints, Python peers, the node binaries, then
# every test (unit and end-to-end). End-to-end tests put themselves in private network namespaces
# (tests/src/lib.rs).
set -euo pipefail
cd "$(dirname "$0")/.."
launch_scripts/setup.sh
python3 tools/figures.py --check  # each README table of figures is what its JSON in figures/ renders
if cargo fmt --version >/dev/null 2>&1 && cargo clippy --version >/dev/null 2>&1; then
  cargo fmt --all --check
  cargo clippy --release --workspace --all-targets --quiet -- -D warnings
elif [ "${CI:-}" = true ]; then
  echo "CI needs rustfmt and clippy (rustup component add rustfmt clippy)" >&2; exit 1
else
  echo "skipped fmt and clippy: rustup component add rustfmt clippy to check them" >&2
fi
RUSTDOCFLAGS="-D warnings" cargo doc --release --workspace --no-deps --quiet
tests/setup.sh
# The binaries the end-to-end tests start (benchmarks are built when run).
cargo build --release --bin intake --bin planner --bin placer --bin arm_sim --bin executor --bin vr_sim --bin recorder \
    --bin viz --bin cell_description --bin packing
cargo test --release --workspace "$@"
