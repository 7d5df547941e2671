#!/usr/bin/env bash
# Inference speed of the default encoder-decoder: rtw (bench_nn, BM_Inference through rtw-cnn's
# block runner, --both: encoder, decoder, physics and trust channels) against PyTorch CPU
# (encoder + decoder on the whole signal, python/rtwm_torch.py bench), same weights, same run.
# Usage: bench/nn_vs_torch.sh [BUILD_DIR]
set -euo pipefail
build=${1:-build}
src=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if ! /usr/bin/python3 -c 'import torch' 2>/dev/null; then
  echo "torch does not import (scripts/install-deps --torch): no PyTorch ratio" >&2
  exit 0
fi
"$src/python/rtwm_torch.py" random -o "$tmp/default.rtwm"
n=262144
printf '%-8s %14s %14s %8s %18s %18s %8s\n' threads rtw_wall/s torch_wall/s ratio rtw_cpu/s torch_cpu/s ratio
for threads in 1 2; do
  RTW_BENCH_MODEL="$tmp/default.rtwm" "$build/bench/bench_nn" \
    --benchmark_filter="BM_Inference/samples:$n/threads:$threads/both:2/linear:0/" \
    --benchmark_repetitions=3 --benchmark_format=json >"$tmp/rtw.json" 2>/dev/null
  read -r rtw_wall rtw_cpu < <(/usr/bin/python3 - "$tmp/rtw.json" "$n" <<'PY'
import json, sys
runs = [b for b in json.load(open(sys.argv[1]))["benchmarks"] if b.get("run_type") == "iteration"]
n = int(sys.argv[2])
wall = max(b["items_per_second"] for b in runs)
cpu = max(n / (b["cpu_time"] * {"ms": 1e-3, "us": 1e-6, "ns": 1e-9, "s": 1}[b["time_unit"]]) for b in runs)
print(wall, cpu)
PY
)
  read -r torch_wall torch_cpu < <("$src/python/rtwm_torch.py" bench "$tmp/default.rtwm" --samples $n --threads $threads)
  # CPU rates are meaningful single-threaded only (Google Benchmark times the main thread).
  awk -v t=$threads -v rw="$rtw_wall" -v tw="$torch_wall" -v rc="$rtw_cpu" -v tc="$torch_cpu" 'BEGIN {
    if (t == 1) printf "%-8d %14.0f %14.0f %8.2f %18.0f %18.0f %8.2f\n", t, rw, tw, rw / tw, rc, tc, rc / tc
    else printf "%-8d %14.0f %14.0f %8.2f %18s %18s %8s\n", t, rw, tw, rw / tw, "-", "-", "-" }'
done
