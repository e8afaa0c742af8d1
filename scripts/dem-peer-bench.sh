#!/usr/bin/env bash
# The DEM column side by side on this machine: granflow-gpu's CPU path and LIGGGHTS 3.8
# (Debian package `liggghts`, inputs in ../shared/peers/liggghts/), same grains, contact
# parameters, critical ratio and core count, LIGGGHTS with the tangential dashpot on and off.
#
# Throughput (default), particle-steps per second, in two states of the column: the first
# steps of the collapse (`granflow-gpu bench`, the gate open; the first TRUN seconds of
# LIGGGHTS's collapse, its last "Loop time" line), in which most contacts open for a while,
# and the settled column at rest behind its gate, every contact of the packing (`bench
# --gate-closed`; the last 0.02 s chunk of LIGGGHTS's settling, the "Loop time" line before
# the collapse's). FULL=1 adds the time to solution of both (settle + 2 s, whole
# process, wall clock) and the throughput over the whole 2 s collapse of each.
#
#   scripts/dem-peer-bench.sh                     # CR=0.03 THREADS=1 STEPS=5000 TRUN=0.05
#   CR=0.02 THREADS=2 FULL=1 scripts/dem-peer-bench.sh
#   INTEGRATOR=gear ITERS=2 CR=0.01 scripts/dem-peer-bench.sh   # our other settings
#   PEER_RUNS=0 FULL=1 scripts/dem-peer-bench.sh                 # ours alone
set -euo pipefail
cd "$(dirname "$0")/.."
cr=${CR:-0.03}
threads=${THREADS:-1}
steps=${STEPS:-5000}
trun=${TRUN:-0.05}
integrator=${INTEGRATOR:-verlet}
iters=${ITERS:-1}
peer=$(readlink -f "${PEER:-../shared/peers/liggghts}")
command -v liggghts >/dev/null || { echo "liggghts not found: apt-get install -y liggghts openmpi-bin" >&2; exit 1; }
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
cargo build --release -q
bin=$PWD/target/release/granflow-gpu
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sets=(--set "dem.integrator=\"$integrator\"" --set "dem.critical_ratio=$cr" --set "scene.settle_critical_ratio=$cr" --set "dem.corrector_iterations=$iters")

echo "== granflow-gpu, CPU path, $threads thread(s), $integrator, cr $cr, $iters force evaluation(s) per step"
RAYON_NUM_THREADS=$threads "$bin" bench configs/column.toml --backend cpu --steps "$steps" "${sets[@]}" 2>&1 | grep -v '^settl'
RAYON_NUM_THREADS=$threads "$bin" bench configs/column.toml --backend cpu --steps "$steps" --gate-closed "${sets[@]}" 2>&1 | grep -v '^settl'

python3 "$peer/gen_data.py" "$work/column.data" 12345 0.05 >/dev/null
lig() { # tdamp trun nset tmin log
    (cd "$work" && mpirun -np "$threads" liggghts -in "$peer/in.column" -var cr "$cr" -var data column.data -var out . \
        -var tdamp "$1" -var trun "$2" -var nset "$3" -var tmin "$4" -log "$5" >/dev/null 2>&1)
}
rate() { # log [k]: particle-steps/s of the k-th run from the end (1: the collapse; 2: the last settling chunk)
    grep 'Loop time of' "$work/$1" | tail -"${2:-1}" | head -1 | awk '{printf "%.3e particle-steps/s (%d steps in %.2f s)", $9 * $12 / $4, $9, $4}'
}
peer_runs=${PEER_RUNS:-1}
for tdamp in on off; do
    [ "$peer_runs" = 1 ] || break
    lig "$tdamp" "$trun" 100 0.3 "log.$tdamp"
    echo "LIGGGHTS, $threads rank(s), cr $cr, tangential dashpot $tdamp: collapse $(rate "log.$tdamp"); settled column at rest $(rate "log.$tdamp" 2)"
done

if [ "${FULL:-0}" = 1 ]; then
    echo "== time to solution: settle + 2 s"
    out=$work/ours
    t0=$(date +%s.%N)
    RAYON_NUM_THREADS=$threads "$bin" run configs/column.toml --backend cpu --quiet --out "$out" "${sets[@]}" \
        --set "scene.prepared_dir=\"$work/prepared\"" >/dev/null
    t1=$(date +%s.%N)
    python3 - "$out/summary.json" "$t0" "$t1" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print(f"granflow-gpu: {float(sys.argv[3]) - float(sys.argv[2]):.1f} s wall (settle {s['settle_wall_s']:.1f} s, run {s['wall_s']:.1f} s, "
      f"{s['particle_steps_per_s']:.3e} particle-steps/s over the collapse), "
      f"H_i {100*s['H_i']:.2f} cm, H_f {100*s['H_f']:.2f} cm, L_f {100*s['L_f']:.2f} cm")
PY
    for tdamp in on off; do
        [ "$peer_runs" = 1 ] || break
        t0=$(date +%s.%N)
        lig "$tdamp" 2.0 100 0.3 "full.$tdamp"
        t1=$(date +%s.%N)
        res=$(cd "$work" && python3 "$peer/post.py" final.dump --settled settled.dump 2>/dev/null | tr '\n' ' ')
        echo "LIGGGHTS, tangential dashpot $tdamp: $(echo "$t1 - $t0" | bc) s wall, collapse $(rate "full.$tdamp"); $res"
    done
fi
