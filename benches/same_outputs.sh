#!/usr/bin/env bash
# Does a change alter any output? Runs every bundled scenario with two builds of forcelattice
# and compares what they write: result.json without its timing fields (and the free-text
# description), and every other file (CSV, .npy, field.vti, SVG) byte for byte. Files only the
# new build writes are named on NEW lines (not a difference: an old build may predate them).
#
#   git worktree add /tmp/old <commit> && (cd /tmp/old && cargo build --release)
#   cargo build --release
#   bash benches/same_outputs.sh /tmp/old/target/release/forcelattice target/release/forcelattice
#
# Prints one DIFF line per differing file and exits 1, or prints SAME and exits 0.
set -u
cd "$(dirname "$0")/.."
old=$(realpath "$1"); new=$(realpath "$2")
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
strip() {
  python3 - "$1" <<'PY'
import json, sys
SKIP = {"timing", "seconds", "elapsed", "updates_per_second", "wall_seconds",
        "propagate_seconds", "version", "description"}
def s(o):
    if isinstance(o, dict):
        return {k: s(v) for k, v in o.items() if k not in SKIP}
    if isinstance(o, list):
        return [s(v) for v in o]
    return o
print(json.dumps(s(json.load(open(sys.argv[1]))), sort_keys=True, indent=0))
PY
}
bad=0
for f in scenarios/*.json; do
  n=$(basename "$f" .json)
  for side in old new; do
    bin=$old; [ "$side" = new ] && bin=$new
    "$bin" run "$f" --threads 1 --out "$work/$side/$n" >/dev/null 2>"$work/$side.$n.err" \
      || { echo "FAIL $side run $n: $(tail -1 "$work/$side.$n.err")"; bad=1; }
  done
  for g in "$work/old/$n"/*; do
    b=$(basename "$g")
    if [ ! -f "$work/new/$n/$b" ]; then echo "DIFF $n/$b missing"; bad=1; continue; fi
    if [ "$b" = result.json ]; then
      cmp -s <(strip "$g") <(strip "$work/new/$n/$b") || { echo "DIFF $n/result.json"; bad=1; }
    else
      cmp -s "$g" "$work/new/$n/$b" || { echo "DIFF $n/$b"; bad=1; }
    fi
  done
  for g in "$work/new/$n"/*; do
    [ -e "$work/old/$n/$(basename "$g")" ] || echo "NEW $n/$(basename "$g")"
  done
done
[ $bad = 0 ] && echo "SAME: every output of every bundled scenario matches"
exit $bad
