#!/usr/bin/env bash
# The whole test suite, as the README's test command and .ci/run run it:
#   1. cargo test --release (the Rust library, the CLI, the integration tests);
#   2. the Python module built from python/ into a local virtualenv (.venv/, or
#      $FORCELATTICE_VENV) with maturin, pytest, numpy and matplotlib from the package registry
#      when they are missing, then pytest python/tests (API, errors, equality with the CLI's
#      result.json, Monte Carlo, shards and merge, examples/quickstart.py).
set -euo pipefail
cd "$(dirname "$0")/.."
t0=$SECONDS

# also builds target/release/forcelattice, the CLI the Python tests compare with (a separate
# `cargo build --release` would build it again: without the dev-dependencies, its features differ)
cargo test --release
t_rust=$((SECONDS - t0))

venv=${FORCELATTICE_VENV:-.venv}
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
py="$venv/bin/python"
missing=()
for m in maturin pytest numpy matplotlib; do
    "$py" -c "import $m" 2>/dev/null || missing+=("$m")
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "installing into $venv: ${missing[*]}"
    "$py" -m pip install --quiet "${missing[@]}"
fi
# `pip install ./python`, with the venv's maturin (no isolated build environment to download)
PATH="$PWD/$venv/bin:$PATH" "$py" -m pip install --quiet --no-build-isolation --no-deps \
    --force-reinstall ./python
t_build=$((SECONDS - t0 - t_rust))

"$py" -m pytest python/tests -q
echo "run_all: rust ${t_rust}s, python module ${t_build}s, python tests $((SECONDS - t0 - t_rust - t_build))s, total $((SECONDS - t0))s"
