#!/usr/bin/env bash
# The performance table of issue 15 in one run (release build, this machine, about 3 minutes):
#
#   python3 -m venv /tmp/venv && /tmp/venv/bin/pip install numpy
#   PYTHON=/tmp/venv/bin/python bash benches/perf_report.sh          # the table
#   FORCELATTICE_ISA=avx2 PYTHON=... bash benches/perf_report.sh     # the same at AVX2
#
# Prints ONE table: the CPU model, the ISA level in use, the load average, NumPy's rate and ours
# (whole process, one thread, unchecked and checked) with the ratios measured in this run, then
# the wide-row and ensemble rows (2e6-wide slab against the cache-resident rate, an ensemble on
# one and two threads, a short wide ensemble). PYTHON (default python3) needs NumPy; nothing else.
# `--quick` (passed on) runs a tenth of the layers, as a smoke test. The criterion benches
# (`cargo bench`) cover every rule and width; CI runs no benches.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON="${PYTHON:-python3}"
if ! "$PYTHON" -c 'import numpy' 2>/dev/null; then
  echo "perf_report: $PYTHON has no NumPy; make a venv: python3 -m venv /tmp/venv && /tmp/venv/bin/pip install numpy, then PYTHON=/tmp/venv/bin/python bash $0" >&2
  exit 1
fi
cargo build --release --quiet --bin forcelattice
echo "rustc: $(rustc --version)"
# OPENBLAS_* may be set for old OpenBLAS builds; they slow a current NumPy (which calls no BLAS here)
exec env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE "$PYTHON" benches/perf_report.py "$@"
