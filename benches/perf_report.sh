#!/usr/bin/env bash
# Reproduce the performance table of docs/performance.md (release build, this machine).
#
#   bash benches/perf_report.sh
#
# Prints: the machine, single-core grain-update rates of the target cases (best wall-clock rate of
# several runs, and the rate per CPU second, which is the fairer per-core figure on a shared
# machine), in-layer threading of a 2e6-wide slab, ensemble scaling on 1 and 2 threads, and the
# NumPy comparison. The criterion benches (`cargo bench`) cover every rule and width.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --examples --bins
P=target/release/examples/throughput
echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo "rustc: $(rustc --version)"
row() { # name rule width layers reps samples
  read -r wall cpu < <(TENSION=unchecked RAYON_NUM_THREADS=1 "$P" "$2" "$3" "$4" "$5" "${6:-8}")
  read -r cwall ccpu < <(TENSION=allow RAYON_NUM_THREADS=1 "$P" "$2" "$3" "$4" "$5" "${6:-8}")
  printf '| %s | %s | %.2e | %.2e | %.2e | %.2e |\n' "$1" "$3" "$wall" "$cpu" "$cwall" "$ccpu"
}
echo
echo "unchecked: tension = \"unchecked\" (propagation alone); checked: the default, every contact checked each layer"
echo
echo "| case (periodic slab, 1 thread) | width | unchecked, best wall | unchecked, per CPU s | checked, best wall | checked, per CPU s |"
echo "|---|---|---|---|---|---|"
row "three-neighbour θ=35° α=0.7" '{"kind":"three_neighbour","theta_deg":35,"alpha":0.7}' 4096 4000 20
row "symmetric θ=30°" '{"kind":"symmetric","theta_deg":30}' 4096 4000 20
row "asymmetric θL=40° θR=20°" '{"kind":"asymmetric","theta_left_deg":40,"theta_right_deg":20}' 4096 4000 20
row "q-model N=3 fixed q" '{"kind":"q_model","neighbours":3,"q":[0.2,0.5,0.3]}' 4096 4000 20
row "noisy q-model N=2, q ~ U[0,1]" '{"kind":"q_model","neighbours":2,"q":{"uniform":[0,1]}}' 4096 2000 10 8
row "noisy three-neighbour, α ~ U[0,1.4]" '{"kind":"three_neighbour","theta_deg":35,"alpha":{"uniform":[0,1.4]}}' 4096 2000 10 8
echo
echo "| wide slab, three-neighbour | width | threads | updates/s (best wall) |"
echo "|---|---|---|---|"
for t in 1 2; do
  read -r wall cpu < <(TENSION=unchecked RAYON_NUM_THREADS=$t "$P" '{"kind":"three_neighbour","theta_deg":35,"alpha":0.7}' 2000000 200 3)
  printf '| three-neighbour | 2000000 | %s | %.2e |\n' "$t" "$wall"
done
echo
echo "ensemble scaling (criterion, cargo bench --bench ensemble):"
cargo bench --quiet --bench ensemble 2>/dev/null | grep -E "^ensemble|thrpt" || true
echo
env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE python3 benches/numpy_baseline.py
