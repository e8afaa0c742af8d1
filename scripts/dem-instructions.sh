#!/usr/bin/env bash
# What one DEM step on the settled column costs in instructions and mispredicted branches,
# per function, counted by valgrind's cachegrind (one thread, `granflow-gpu bench`): the
# same count on every run, however busy the machine, where wall times here scatter by 30%
# and more. The bench runs twice (STEPS and 2 x STEPS steps) and the difference is printed:
# the cost of steps STEPS to 2 x STEPS after the gate opens, with the loading and settling
# of the column left out. The column loosens as it starts to move (steps 300-600 run 1.65
# million instructions each, steps 600-1200 1.13 million), so compare binaries at the same
# STEPS.
#
#   scripts/dem-instructions.sh                       # the config's setting, STEPS=500
#   BIN=/tmp/other-build scripts/dem-instructions.sh  # another binary, to compare
#   STEPS=1000 CONFIG=configs/column.toml scripts/dem-instructions.sh --set dem.critical_ratio=0.05
#
# A count is not a time: cachegrind's branch predictor is simpler than the processor's, and
# an instruction may take a fraction of a cycle or a cache miss. A change that adds
# instructions to save mispredictions must still be timed (docs/validation.md, "Measured:
# cost", tried and left).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "valgrind not found: apt-get install -y valgrind" >&2; exit 1; }
steps=${STEPS:-500}
config=${CONFIG:-configs/column.toml}
if [ -z "${BIN:-}" ]; then
  cargo build --release -q
  BIN=$PWD/target/release/granflow-gpu
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# the settled column is prepared (and stored) outside valgrind
RAYON_NUM_THREADS=1 "$BIN" bench "$config" --backend cpu --steps 10 "$@" >/dev/null
for n in "$steps" $((2 * steps)); do
  RAYON_NUM_THREADS=1 valgrind --tool=cachegrind --cache-sim=no --branch-sim=yes \
    --cachegrind-out-file="$work/cg.$n" "$BIN" bench "$config" --backend cpu --steps "$n" "$@" >/dev/null 2>&1
done
python3 - "$work/cg.$steps" "$work/cg.$((2 * steps))" "$steps" <<'EOF'
import sys
from collections import defaultdict

def read(path):
    """Per function: instructions (Ir), conditional branches (Bc) and their mispredictions (Bcm)."""
    events, per_fn, fn = None, defaultdict(lambda: [0, 0, 0]), None
    for line in open(path):
        if line.startswith("events:"):
            events = line.split()[1:]
        elif line.startswith("fn="):
            fn = line[3:].strip()
        elif line[:1].isdigit() and fn is not None:
            v = dict(zip(events, map(int, line.split()[1:])))
            for k, e in enumerate(("Ir", "Bc", "Bcm")):
                per_fn[fn][k] += v.get(e, 0)
    return per_fn

a, b, steps = read(sys.argv[1]), read(sys.argv[2]), int(sys.argv[3])
diff = {f: [(b[f][k] - a.get(f, [0, 0, 0])[k]) / steps for k in range(3)] for f in b}
total = [sum(v[k] for v in diff.values()) for k in range(3)]
print(f"per step, one thread: {total[0]:,.0f} instructions, {total[1]:,.0f} conditional branches, {total[2]:,.0f} mispredicted")
print(f"{'instructions':>14} {'share':>6} {'mispredicted':>13}  function")
for f, v in sorted(diff.items(), key=lambda kv: -kv[1][0])[:15]:
    if v[0] < 0.002 * total[0]:
        break
    name = f.split("::")[-2:] if "::" in f else [f]
    print(f"{v[0]:>14,.0f} {100 * v[0] / total[0]:>5.1f}% {v[2]:>13,.0f}  {'::'.join(name)}")
EOF
