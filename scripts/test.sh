#!/usr/bin/env bash
# Run the whole flexair test suite (Rust and Python) on a fresh machine.
# Installs what it needs: a Python venv in .venv with maturin, pytest, numpy and the mcap reader.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}"
export OPENBLAS_NUM_THREADS=1
# A one-off build gains nothing from incremental state, which costs gigabytes of disk.
export CARGO_INCREMENTAL="${CARGO_INCREMENTAL:-0}"

echo "== Disk before the build"
df -h "$CARGO_TARGET_DIR" 2>/dev/null || df -h .

echo "== Rust tests"
cargo test --workspace --all-targets

echo "== Python environment"
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip >/dev/null
.venv/bin/python -m pip install --quiet -r scripts/requirements-test.txt

echo "== Python extension (maturin develop)"
cargo build -p flexair-cli
if [ -f crates/flexair-py/pyproject.toml ]; then
  (cd crates/flexair-py && VIRTUAL_ENV="$root/.venv" PATH="$root/.venv/bin:$PATH" \
    "$root/.venv/bin/maturin" develop --quiet)
fi

echo "== Disk after the build"
du -sh "$CARGO_TARGET_DIR" 2>/dev/null || true

echo "== Python tests"
FLEXAIR_BIN="$CARGO_TARGET_DIR/debug/flexair" .venv/bin/python -m pytest -q tests/python
