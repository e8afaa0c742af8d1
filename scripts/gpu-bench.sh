#!/usr/bin/env bash
# Every GPU benchmark of the project in one call, for a machine with a GPU; never in tests
# or CI. Prints each `granflow-gpu bench` line (GPU path, and the CPU path on the same
# machine beside it) and writes them to $OUT/gpu-bench.txt when OUT is set.
#
#   scripts/gpu-bench.sh                 # builds target/release/granflow-gpu if missing
#   BIN=path/to/granflow-gpu scripts/gpu-bench.sh
#
# DEM: the settled a = 4 column (1275 grains; settled on the GPU first when .granflow-cache/prepared/ has
# no state for it), the config's setting (Verlet, cr 0.03) and the Gear reference
# (cr 0.01, two corrector iterations), then the 97 336-grain 3D channel
# (configs/large/column3d_dem.toml at 46^3, where a step is not bound by the cost of a
# dispatch): us per step, particle-steps/s and how often the neighbour lists were rebuilt.
# LBM: the plain D3Q19 box (../shared/peers/lbm/periodic.toml) at 128^3, 256^3 and 384^3:
# MLUPS, its memory traffic and that traffic as a share of the device's measured copy
# bandwidth (FluidX3D reaches 75-85%); the general pass on the 256^3 box (regularised
# collision) with f32 and with f16 population storage (lbm.population_storage); then the
# column (configs/column_lbm.toml, f32 and f16) and the 1e7-node 3D column
# (configs/large/column3d_lbm.toml, f32 and f16), MLUPS on all and on fluid nodes.
set -uo pipefail
cd "$(dirname "$0")/.."
bin=${BIN:-target/release/granflow-gpu}
[ -x "$bin" ] || cargo build --release || exit 1
log=${OUT:+$OUT/gpu-bench.txt}
say() { if [ -n "$log" ]; then tee -a "$log"; else cat; fi; }
{
    echo "== $(date -u +%FT%TZ) $(uname -m)"
    "$bin" info
    nvidia-smi --query-gpu=name,memory.total,clocks.max.sm --format=csv,noheader 2>/dev/null || true
} 2>&1 | say
run() { echo "== $*"; "$bin" bench "$@" 2>&1 | grep -v '^  settling'; }
{
    run configs/column.toml --backend gpu cpu --steps 20000
    # the settled packing at rest (every contact), where the collapse's first steps loosen it
    run configs/column.toml --backend gpu cpu --steps 20000 --gate-closed
    run configs/column.toml --backend gpu --steps 5000 --set 'dem.integrator="gear"' --set dem.critical_ratio=0.01 \
        --set scene.settle_critical_ratio=0.01 --set dem.corrector_iterations=2
    side=0.092001
    run configs/large/column3d_dem.toml --backend gpu cpu --steps 200 --set scene.columns=46 --set scene.layers=46 --set scene.rows=46 \
        --set scene.gate_x=$side --set "domain.size=[0.460005,$side,0.11500125]"
    for n in 128 256 384; do
        m=$(python3 -c "print($n / 1000)")
        run ../shared/peers/lbm/periodic.toml --backend gpu --steps 1000 --set "domain.size=[$m,$m,$m]" --set "scene.block_max=[$m,$m,$m]"
    done
    run ../shared/peers/lbm/periodic.toml --backend cpu --steps 50 --set "domain.size=[0.256,0.256,0.256]" --set "scene.block_max=[0.256,0.256,0.256]"
    # the general pass on the same box: two copies of f32, then of f16 pairs (half the traffic)
    for s in f32 f16; do
        run ../shared/peers/lbm/periodic.toml --backend gpu --steps 500 --set "domain.size=[0.256,0.256,0.256]" --set "scene.block_max=[0.256,0.256,0.256]" \
            --set 'lbm.collision="regularized"' --set "lbm.population_storage=\"$s\""
    done
    run configs/column_lbm.toml --backend gpu cpu --steps 2000
    run configs/column_lbm.toml --backend gpu --steps 2000 --set 'lbm.population_storage="f16"'
    # the 1e7-node 3D column: the free-surface step over the active tiles at scale
    run configs/large/column3d_lbm.toml --backend gpu --steps 200
    run configs/large/column3d_lbm.toml --backend gpu --steps 200 --set 'lbm.population_storage="f16"'
} 2>&1 | say
