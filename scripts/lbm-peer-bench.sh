#!/usr/bin/env bash
# The plain D3Q19 box side by side on this machine: granflow-gpu (CPU path, f64; lavapipe,
# f32) and lbmpy 2.0's generated D3Q19 SRT kernel (../shared/peers/lbm/lbmpy_bench.py,
# `pip install lbmpy==2.0`), same box, same thread count, one after the other in one run;
# then the free-surface column (configs/column_lbm.toml) on both of our paths.
#
#   scripts/lbm-peer-bench.sh                      # SIZES="64 128 256" THREADS=2 REPS=3
#   SIZES=128 REPS=5 scripts/lbm-peer-bench.sh
#   GPU=0 PEER=0 scripts/lbm-peer-bench.sh         # our CPU path alone
#
# Each of our lines is one `granflow-gpu bench` (stepping only, after 10 warm-up steps);
# REPS repetitions, the median and the spread (min-max) are printed. lbmpy prints its own
# median of REPS repetitions of the kernel alone (--kernel-only), FP64 and FP32, generated for
# this processor (--target native; LBMPY_TARGET=avx512 asks for AVX-512, which fails to
# compile where the processor lacks it).
set -euo pipefail
cd "$(dirname "$0")/.."
sizes=${SIZES:-"64 128 256"}
threads=${THREADS:-2}
reps=${REPS:-3}
peer=$(readlink -f "${PEER_DIR:-../shared/peers/lbm}")
cargo build --release -q
bin=$PWD/target/release/granflow-gpu

stats() { # values... -> "median (min-max)"
    python3 -c 'import sys, statistics as s; v = sorted(float(x) for x in sys.argv[1:]); print(f"{s.median(v):.1f} MLUPS median of {len(v)} ({v[0]:.1f}-{v[-1]:.1f})")' "$@"
}
ours() { # size backend steps
    local m
    m=$(python3 -c "print($1 / 1000)")
    local v=()
    for _ in $(seq "$reps"); do
        v+=("$(RAYON_NUM_THREADS=$threads "$bin" bench "$peer/periodic.toml" --backend "$2" --steps "$3" \
            --set "domain.size=[$m,$m,$m]" --set "scene.block_max=[$m,$m,$m]" 2>/dev/null | grep -o '[0-9.]* MLUPS,' | head -1 | cut -d' ' -f1)")
    done
    echo "granflow-gpu $2, ${1}^3, $threads threads: $(stats "${v[@]}")"
}
for n in $sizes; do
    steps=$((n <= 64 ? 400 : (n <= 128 ? 100 : 20)))
    echo "== plain D3Q19 box ${n}^3 (periodic, constant tau)"
    ours "$n" cpu "$steps"
    if [ "${PEER:-1}" = 1 ]; then
        for dt in float64 float32; do
            python3 "$peer/lbmpy_bench.py" --size "$n" --threads "$threads" --dtype "$dt" --steps "$steps" --reps "$reps" --kernel-only --target "${LBMPY_TARGET:-native}" 2>/dev/null \
                | python3 -c 'import json, sys; r = json.loads(sys.stdin.readlines()[-1]); v = sorted(r["mlups"]); print("lbmpy 2.0 %s, %d^3, %d threads: %.1f MLUPS median of %d (%.1f-%.1f)" % (r["dtype"], r["size"], r["threads"], r["median"], len(v), v[0], v[-1]))'
        done
    fi
    [ "${GPU:-1}" = 1 ] && ours "$n" gpu "$steps"
done
echo "== the column, configs/column_lbm.toml (free surface, frictional rheology)"
for b in cpu $([ "${GPU:-1}" = 1 ] && echo gpu); do
    "$bin" bench configs/column_lbm.toml --backend "$b" --steps $([ "$b" = cpu ] && echo 5000 || echo 500) 2>/dev/null
done
