#!/usr/bin/env bash
# Regenerate every picture in docs/ (each docs/*.svg) from the bundled scenarios, with the
# commands a user would type (printed as they run). Each run writes into a scratch directory
# (its --out), and the picture is copied from there.
#
#   docs/gallery.sh [OUT_DIR]          # OUT_DIR defaults to docs/
#   FORCELATTICE_BIN=path/to/forcelattice docs/gallery.sh /tmp/pictures
#
# FORCELATTICE_BIN defaults to target/release/forcelattice and FORCELATTICE_SILO_FILLS to
# target/release/examples/silo_fills (FORCELATTICE_CONE_PROFILES to cone_profiles and FORCELATTICE_CONE_LATTICE to
# cone_lattice_profiles beside it) (build both with `cargo build --release --examples`). tests/gallery.rs runs this script and checks that it writes every
# picture the README and docs/*.md show.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
abs() { case $1 in /*) printf '%s\n' "$1" ;; *) printf '%s\n' "$PWD/$1" ;; esac; }
bin=$(abs "${FORCELATTICE_BIN:-$root/target/release/forcelattice}")
out=$(abs "${1:-$root/docs}")
if [ ! -x "$bin" ]; then
    echo "gallery.sh: no forcelattice binary at $bin: run \`cargo build --release\` or set FORCELATTICE_BIN" >&2
    exit 1
fi
mkdir -p "$out"
work=$(mktemp -d "${TMPDIR:-/tmp}/forcelattice-gallery.XXXXXX")
trap 'rm -rf "$work"' EXIT
cd "$root"

# fl ARGS...: run `forcelattice ARGS...` (shown as a user types it), its log in the scratch dir
n=0
fl() {
    n=$((n + 1))
    echo "forcelattice $*"
    if ! "$bin" "$@" >"$work/log-$n.txt" 2>&1; then
        cat "$work/log-$n.txt" >&2
        echo "gallery.sh: \`forcelattice $*\` failed" >&2
        exit 1
    fi
}
# pic RUN FILE NAME: copy RUN's FILE to OUT/NAME
pic() {
    cp "$work/$1/$2" "$out/$3"
    echo "  -> $3"
}

fl run scenarios/poured_wedge.json --out "$work/poured_wedge"
pic poured_wedge base.svg poured_wedge_base.svg
pic poured_wedge profiles.svg poured_wedge_profiles.svg
pic poured_wedge coulomb.svg poured_wedge_coulomb.svg

# the centreline of the same pile at 100 layers, both junctions (docs/continuum.md)
fl run scenarios/poured_wedge.json --set lattice.layers=100 --set 'output.profiles=[]' \
    --out "$work/centreline_linear"
pic centreline_linear base.svg centreline_linear.svg
fl run scenarios/poured_wedge.json --set lattice.layers=100 --set 'output.profiles=[]' \
    --set lattice.centreline=centre_grain --out "$work/centreline_centre_grain"
pic centreline_centre_grain base.svg centreline_centre_grain.svg

fl run scenarios/trollope_wedge.json --out "$work/trollope_wedge"
pic trollope_wedge base.svg trollope_wedge_base.svg

fl run scenarios/response_trollope.json --out "$work/response_trollope"
pic response_trollope response.svg response_trollope.svg

fl run scenarios/response_asymmetric.json --out "$work/response_asymmetric"
pic response_asymmetric response.svg response_asymmetric.svg

fl run scenarios/response_three_neighbour.json --out "$work/response_three_neighbour"
pic response_three_neighbour profiles.svg response_three_neighbour_profiles.svg

fl run scenarios/noisy_three_neighbour.json --threads 2 --out "$work/noisy_three_neighbour"
pic noisy_three_neighbour response.svg noisy_three_neighbour_response.svg
pic noisy_three_neighbour profiles.svg noisy_three_neighbour_profiles.svg

fl run scenarios/q_model_simplex.json --threads 2 --out "$work/q_model_simplex"
pic q_model_simplex force_histogram.svg q_model_simplex_histogram.svg

# speed against error (docs/performance.md)
fl sweep scenarios/poured_wedge.json --set 'output.profiles=[]' \
    --param lattice.layers=50,100,200,400,800,1600 --out "$work/poured_wedge_sweep"
pic poured_wedge_sweep sweep.svg sweep_poured_wedge.svg

fl sweep scenarios/noisy_three_neighbour.json --set 'output.profiles=[]' \
    --param samples=50,100,200,400,800,1600 --threads 2 --out "$work/noisy_three_neighbour_sweep"
pic noisy_three_neighbour_sweep sweep.svg sweep_noisy_three_neighbour.svg

# the two silo fills side by side (docs/silos.md): a library example, built with the CLI by
# `cargo build --release --examples` (and by `cargo test --release`)
silo=$(abs "${FORCELATTICE_SILO_FILLS:-$root/target/release/examples/silo_fills}")
if [ ! -x "$silo" ]; then
    echo "gallery.sh: no silo_fills example at $silo: run \`cargo build --release --examples\` or set FORCELATTICE_SILO_FILLS" >&2
    exit 1
fi
n=$((n + 1))
echo "cargo run --release --example silo_fills $out/silo_fills.svg"
if ! "$silo" "$out/silo_fills.svg" >"$work/log-$n.txt" 2>&1; then
    cat "$work/log-$n.txt" >&2
    echo "gallery.sh: the silo_fills example failed" >&2
    exit 1
fi
echo "  -> silo_fills.svg"

# cone base profiles by the OSL theory (docs/cone-theory.md): a library example beside silo_fills
cone=$(abs "${FORCELATTICE_CONE_PROFILES:-$(dirname "$silo")/cone_profiles}")
n=$((n + 1))
echo "cargo run --release --example cone_profiles $out/cone_base_profiles.svg"
if ! "$cone" "$out/cone_base_profiles.svg" >"$work/log-$n.txt" 2>&1; then
    cat "$work/log-$n.txt" >&2
    echo "gallery.sh: the cone_profiles example failed (at $cone: \`cargo build --release --examples\` or set FORCELATTICE_CONE_PROFILES)" >&2
    exit 1
fi
echo "  -> cone_base_profiles.svg"

# a sieved and a poured cone of 100 layers on the lattice against theory (docs/cones.md)
lattice_cones=$(abs "${FORCELATTICE_CONE_LATTICE:-$(dirname "$silo")/cone_lattice_profiles}")
n=$((n + 1))
echo "cargo run --release --example cone_lattice_profiles $out/cone_lattice_profiles.svg"
if ! "$lattice_cones" "$out/cone_lattice_profiles.svg" >"$work/log-$n.txt" 2>&1; then
    cat "$work/log-$n.txt" >&2
    echo "gallery.sh: the cone_lattice_profiles example failed (at $lattice_cones: \`cargo build --release --examples\` or set FORCELATTICE_CONE_LATTICE)" >&2
    exit 1
fi
echo "  -> cone_lattice_profiles.svg"

# the base of a poured pile with a sieved plastic cone (docs/strata.md): a library example
# beside silo_fills
cored=$(abs "${FORCELATTICE_PLASTIC_CONE:-$(dirname "$silo")/plastic_cone}")
n=$((n + 1))
echo "cargo run --release --example plastic_cone $out/plastic_cone_base.svg"
if ! "$cored" "$out/plastic_cone_base.svg" >"$work/log-$n.txt" 2>&1; then
    cat "$work/log-$n.txt" >&2
    echo "gallery.sh: the plastic_cone example failed (at $cored: \`cargo build --release --examples\` or set FORCELATTICE_PLASTIC_CONE)" >&2
    exit 1
fi
echo "  -> plastic_cone_base.svg"

echo "gallery: $n runs, pictures in $out"
