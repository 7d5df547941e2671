#!/usr/bin/env bash
# Training time of the default network on the demo data set: 4 x 60 s of simulated aligned
# ABA + profile at 2667 Hz for training, 60 s for validation (tools/dev/make_nn_demo.py).
# Usage: bench/nn_train.sh [BUILD_DIR] [EPOCHS]   EPOCHS=full: the default training to the end.
set -euo pipefail
build=$(cd "${1:-build}" && pwd)
epochs=${2:-3}
src=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
for s in 1 2 3 4 5; do
  "$src/tools/dev/make_nn_demo.py" --seconds 60 --seed $s |
    "$build/tools/rtw-convert" --from csv --rate 2667 --units 'm/s^2 m' -o d$s.rtw
done
# The paper's physics term: the configuration docs/nn.md's training times were measured with.
args=(--train d1.rtw --train d2.rtw --train d3.rtw --train d4.rtw --val d5.rtw --threads 2
  --physics second-derivative --log log.csv)
[ "$epochs" = full ] || args+=(--epochs "$epochs" --patience 0)
start=$(date +%s.%N)
"$build/tools/rtw-train" "${args[@]}" -o model.rtwm
end=$(date +%s.%N)
awk -F, -v total="$(echo "$end - $start" | bc)" 'NR > 1 { n++; s += $10; last = $0; if ($6 < best || n == 1) { best = $6; be = $1 } }
  END { printf "epochs %d, %.2f s per epoch (mean), %.1f s in all; best validation loss %.4g at epoch %d\n", n, s / n, total, best, be }' log.csv
