#!/usr/bin/env bash
# Large domains end to end on the CPU path (docs/large.md): DEM columns of 1e3 ... 1e6
# grains in a wide channel (configs/large/column3d_dem.toml scaled), plain D3Q19 boxes of
# 1e4 ... 4e7 nodes (../shared/peers/lbm/periodic.toml), and the 1e7-node LBM column
# (configs/large/column3d_lbm.toml), each for a fixed number of steps with frames at the
# start, the middle and the end. For each run: peak host memory (/usr/bin/time), the
# estimate of `check`, time per step (the solver's stages), output size per frame and
# seconds of writing, then the fitted growth exponent of time per step against size.
#
#   scripts/large-bench.sh OUT_DIR [dem|box|column|lavapipe|fit ...]   (default: all but lavapipe)
#
# `lavapipe` runs the largest scenes that fit the software Vulkan adapter (its 128 MiB
# storage binding): a 256^3 plain box and 97 336 grains, `--backend gpu`.
#
# Results: OUT_DIR/results.jsonl (one line per run) and OUT_DIR/<run>/ (the run folders).
# Large runs: about an hour on a 2-core machine with 24 GiB; nothing else should run.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/large-bench.sh OUT_DIR [dem|box|column|fit ...]}
shift || true
parts=${*:-dem box column fit}
backend=cpu
mkdir -p "$out"
bin=${GRANFLOW_BIN:-target/release/granflow-gpu}
[ -x "$bin" ] || cargo build --release
peer_box=${PEER_BOX:-../shared/peers/lbm/periodic.toml}
results="$out/results.jsonl"

# run NAME STEPS CONFIG [--set ...]: one run, its peak memory and summary as a JSON line
one() {
  local name=$1 steps=$2 cfg=$3
  shift 3
  rm -rf "$out/$name"
  local est
  est=$("$bin" check "$cfg" "$@" 2>/dev/null | grep '^host memory' || true)
  /usr/bin/time -f '%M' -o "$out/$name.rss" "$bin" run "$cfg" --backend "$backend" --quiet --out "$out/$name" \
    --set run.max_steps="$steps" "$@" >"$out/$name.log" 2>&1 || { echo "$name failed: $(tail -3 "$out/$name.log")"; return 0; }
  python3 - "$out/$name" "$name" "$(cat "$out/$name.rss")" "$est" >>"$results" <<'EOF'
import json, os, sys
folder, name, rss_kib, est = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
backend = json.load(open(os.path.join(folder, "summary.json"))).get("backend")
s = json.load(open(os.path.join(folder, "summary.json")))
steps = s["steps"]
ss = s.get("stage_seconds") or {}
stage = sum(v for _, v in ss) if isinstance(ss, list) else sum(ss.values())
size = s.get("grains") or s.get("nodes")
f = s["frames"]
print(json.dumps({
    "run": name, "solver": s["solver"], "backend": backend, "size": size, "steps": steps,
    "s_per_step": stage / steps, "wall_s": s["wall_s"],
    "peak_host_gib": rss_kib / 1048576.0, "check": est,
    "frames": f["written"], "mib_per_frame": f["bytes"] / f["written"] / 1048576.0,
    "largest_frame_mib": f["largest_bytes"] / 1048576.0,
    "write_s_per_frame": f["write_s"] / f["written"], "slowest_frame_s": f["slowest_s"],
    "bytes_per_item": f["largest_bytes"] / size,
}))
EOF
  tail -1 "$results"
}

for part in $parts; do
  case $part in
  dem)
    # n^3 grains: a cube of grid grains behind a gate, the channel 4 gates long
    for spec in "10 2000" "22 2000" "46 1000" "100 300"; do
      set -- $spec
      n=$1 steps=$2
      python3 - "$n" >"$out/dem_$n.sets" <<'EOF'
import sys
n = int(sys.argv[1]); sp = 2e-3
side = n * sp + 1e-6
print(f"scene.columns={n} scene.layers={n} scene.rows={n} scene.gate_x={side:.6f} domain.size=[{5*side:.6f},{side:.6f},{1.25*side:.6f}]")
EOF
      sets=()
      for s in $(cat "$out/dem_$n.sets"); do sets+=(--set "$s"); done
      dt=1.7507e-6
      half=$(python3 -c "print($steps * $dt / 2)")
      one "dem_$((n*n*n))" "$steps" configs/large/column3d_dem.toml "${sets[@]}" \
        --set run.particle_output_interval="$half" --set run.series_interval="$half" --set run.screen_interval="$half" \
        --set scene.prepared_dir="\"$out/prepared\""
    done
    ;;
  box)
    for spec in "22 400" "46 400" "100 100" "215 30" "300 12" "340 10"; do
      set -- $spec
      n=$1 steps=$2
      size=$(python3 -c "print($n * 1e-3)")
      one "box_$n" "$steps" "$peer_box" --set run.max_time=1.0 --set "domain.size=[$size,$size,$size]" --set "scene.block_max=[$size,$size,$size]" \
        --set run.fluid_output_interval="$(python3 -c "print($steps * 1e-4 / 2)")" --set run.series_interval="$(python3 -c "print($steps * 1e-4 / 2)")"
    done
    ;;
  column)
    one column3d_lbm 500 configs/large/column3d_lbm.toml --set run.fluid_output_interval=0.0005 --set run.series_interval=0.0005
    ;;
  lavapipe)
    backend=gpu
    one gpu_box_256 20 "$peer_box" --set run.max_time=1.0 --set "domain.size=[0.256,0.256,0.256]" --set "scene.block_max=[0.256,0.256,0.256]" \
      --set run.fluid_output_interval=0.001 --set run.series_interval=0.001
    n=46; side=$(python3 -c "print($n * 2e-3 + 1e-6)")
    one gpu_dem_97336 200 configs/large/column3d_dem.toml --set scene.columns=$n --set scene.layers=$n --set scene.rows=$n \
      --set scene.gate_x="$side" --set "domain.size=[$(python3 -c "print(5 * $side)"),$side,$(python3 -c "print(1.25 * $side)")]" \
      --set run.particle_output_interval=0.0002 --set run.series_interval=0.0002 --set run.screen_interval=0.0002 \
      --set scene.prepared_dir="\"$out/prepared\""
    backend=cpu
    ;;
  fit)
    python3 - "$results" <<'EOF'
import json, math, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
for solver, prefix in (("dem", "dem_"), ("lbm", "box_")):
    r = sorted((x for x in rows if x["run"].startswith(prefix) and x.get("backend", "cpu") == "cpu"), key=lambda x: x["size"])
    if len(r) < 2:
        continue
    xs = [math.log(x["size"]) for x in r]; ys = [math.log(x["s_per_step"]) for x in r]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    k = sum((a - mx) * (b - my) for a, b in zip(xs, ys)) / sum((a - mx) ** 2 for a in xs)
    print(f"{solver}: time per step ~ size^{k:.3f} over {r[0]['size']} ... {r[-1]['size']}")
    for a, b in zip(r, r[1:]):
        print(f"  {a['size']:>10} -> {b['size']:>10}: exponent {math.log(b['s_per_step'] / a['s_per_step']) / math.log(b['size'] / a['size']):.3f}")
EOF
    ;;
  *) echo "unknown part $part"; exit 2 ;;
  esac
done
