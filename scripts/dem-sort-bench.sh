#!/usr/bin/env bash
# What the order of the grains in memory costs the CPU path, and what re-sorting them by cell
# (`dem.sort_interval`, src/dem/cpu/sort_grains.rs) wins back: the 3D channel of
# configs/large/column3d_dem.toml at N^3 grains (default 46^3 = 97,336), started from a
# particle file three ways, interleaved REPS times:
#   row       the generator's order (x fastest, then y, then z), never sorted;
#   shuffled  the same grains in a random order (as a file written by another program may
#             list them), never sorted (dem.sort_interval = 0);
#   sorted    the shuffled file with the default sort (every 1000 steps, and at the start).
# Prints the solver's seconds per step (the stages of summary.json) of each run and the
# median of each way. With CACHE=1 it counts instead (valgrind's cachegrind with its cache
# model, one thread, STEPS and 3 x STEPS steps, the difference per grain-step): instructions,
# level-1 and last-level data misses, the same on every run however busy the machine.
#
#   scripts/dem-sort-bench.sh                  # N=46 STEPS=300 REPS=3, two threads
#   CACHE=1 STEPS=10 scripts/dem-sort-bench.sh # counted (about 10 min)
set -euo pipefail
cd "$(dirname "$0")/.."
n=${N:-46}
steps=${STEPS:-300}
reps=${REPS:-3}
if [ -z "${BIN:-}" ]; then
  cargo build --release -q
  BIN=$PWD/target/release/granflow-gpu
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
side=$(python3 -c "print(f'{$n * 2e-3 + 1e-6:.6f}')")
sets=(--set scene.columns="$n" --set scene.layers="$n" --set scene.rows="$n" --set scene.gate_x="$side"
  --set "domain.size=[$(python3 -c "print(f'{5*$side:.6f},{$side:.6f},{1.25*$side:.6f}')")]"
  --set run.particle_output_interval=10 --set run.series_interval=10 --set run.screen_interval=10)
cfg=configs/large/column3d_dem.toml
# the generator's grains, written as a particle file by a run of no steps
"$BIN" run "$cfg" --backend cpu --quiet --out "$work/gen" --set run.max_steps=1 "${sets[@]}" >/dev/null
python3 - "$work/gen/final.particles" "$work/shuffled.particles" <<'EOF'
import random, sys
lines = open(sys.argv[1]).read().splitlines()
body = [l for l in lines[3:] if l.strip()]
random.Random(7).shuffle(body)
open(sys.argv[2], 'w').write('\n'.join(lines[:3] + body) + '\n')
EOF
way() {
  case $1 in
    row) echo "--set scene.particle_file=\"$work/gen/final.particles\" --set dem.sort_interval=0" ;;
    shuffled) echo "--set scene.particle_file=\"$work/shuffled.particles\" --set dem.sort_interval=0" ;;
    sorted) echo "--set scene.particle_file=\"$work/shuffled.particles\"" ;;
  esac
}
if [ "${CACHE:-0}" = 1 ]; then
  command -v valgrind >/dev/null || { echo "valgrind not found: apt-get install -y valgrind" >&2; exit 1; }
  for w in row shuffled sorted; do
    for s in "$steps" $((3 * steps)); do
      # shellcheck disable=SC2046
      RAYON_NUM_THREADS=1 valgrind --tool=cachegrind --cache-sim=yes --branch-sim=no --cachegrind-out-file="$work/$w.$s.cg" \
        "$BIN" run "$cfg" --backend cpu --quiet --out "$work/$w.$s" --set run.max_steps="$s" "${sets[@]}" $(way $w) >/dev/null 2>&1 &
    done
  done
  wait
  python3 - "$work" "$steps" "$((n * n * n))" <<'EOF'
import sys
work, steps, grains = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
def summary(path):
    ev = None
    for l in open(path):
        if l.startswith('events:'): ev = l.split()[1:]
        if l.startswith('summary:'): return dict(zip(ev, map(int, l.split()[1:])))
print(f"per grain-step, steps {steps}..{3 * steps} ({grains} grains, one thread, cachegrind's cache model)")
print(f"{'order':10} {'instr':>8} {'L1 read miss':>13} {'LL read miss':>13} {'L1 write miss':>14} {'LL write miss':>14}")
for w in ['row', 'shuffled', 'sorted']:
    a, b = summary(f"{work}/{w}.{steps}.cg"), summary(f"{work}/{w}.{3 * steps}.cg")
    d = {k: (b[k] - a[k]) / (2 * steps * grains) for k in a}
    print(f"{w:10} {d['Ir']:8.1f} {d['D1mr']:13.2f} {d['DLmr']:13.2f} {d['D1mw']:14.2f} {d['DLmw']:14.2f}")
EOF
  exit 0
fi
for r in $(seq "$reps"); do
  for w in row shuffled sorted; do
    # shellcheck disable=SC2046
    "$BIN" run "$cfg" --backend cpu --quiet --out "$work/$w.$r" --set run.max_steps="$steps" "${sets[@]}" $(way $w) >/dev/null
  done
done
python3 - "$work" "$reps" "$steps" <<'EOF'
import json, statistics, sys
work, reps, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
for w in ['row', 'shuffled', 'sorted']:
    t = []
    for r in range(1, reps + 1):
        s = json.load(open(f"{work}/{w}.{r}/summary.json"))
        t.append(sum(v for _, v in s['stage_seconds']) / steps)
    print(f"{w:9} s/step median {statistics.median(t):.4f} (runs: {', '.join(f'{v:.4f}' for v in t)})")
EOF
