# The PyTorch bridge (python/rtwm_torch.py): PyTorch builds the same networks, loads .rtwm files
# of both versions (the shipped models, one written by rtw-train, ones written by PyTorch
# itself, with and without linear paths) and its forward output matches rtw-cnn's to 1e-5
# relative; a model loaded and exported again is the same file. Skipped (77) where torch does
# not import.
source "$RTW_SOURCE/tests/programs/lib.sh"
/usr/bin/python3 -c 'import torch' 2>/dev/null || exit 77
T="$RTW_SOURCE/python/rtwm_torch.py"
M="$RTW_SOURCE/data/models"
"$RTW_SOURCE/tools/dev/make_nn_demo.py" --seconds 1.5 --seed 3 |
  rtw-convert --from csv --rate 2667 --units 'm/s^2 m' -o d.rtw
check rtw-train --train d.rtw --val d.rtw --encoder 6:5:1,6:5:2,1:5:1 --decoder 6:5:1,1:5:3 \
  --window 512 --batch 4 --epochs 2 --activation gelu -o trained.rtwm
for act in tanh relu elu; do check "$T" random --activation $act --seed 4 -o torch_$act.rtwm; done
check "$T" random --encoder 6:5:1,1:5:2 --decoder 4:3:1,1:3:1 --encoder-linear 301:150 \
  --decoder-linear 40:7 --seed 5 -o torch_linear.rtwm
head -1 torch_linear.rtwm | grep -qx RTWM2 || die "a model with linear paths is not version 2"
head -1 torch_tanh.rtwm | grep -qx RTWM1 || die "a model without linear paths is not version 1"
check "$T" check "$M/default.rtwm" "$M/nophys.rtwm" trained.rtwm torch_tanh.rtwm torch_relu.rtwm \
  torch_elu.rtwm torch_linear.rtwm --bin "$RTW_BIN"
# Loaded into PyTorch and exported again: the same bytes (header order, numbers, checksum).
PYTHONPATH="$RTW_SOURCE/python" /usr/bin/python3 - "$M/default.rtwm" trained.rtwm \
  torch_linear.rtwm <<'PY' || die "load and export are not inverse"
import sys, rtwm_torch
for path in sys.argv[1:]:
    rtwm_torch.export(rtwm_torch.load(path), "again.rtwm")
    if open(path, "rb").read() != open("again.rtwm", "rb").read():
        sys.exit(f"{path}: exported again, the file differs")
PY
# A damaged PyTorch-written file is refused by rtw-cnn too (the two writers agree on the checksum).
head -c -4 torch_tanh.rtwm >cut.rtwm
fails 1 "truncated model file" rtw-cnn --model cut.rtwm --encode -i d.rtw
code=0
"$T" check cut.rtwm --bin "$RTW_BIN" >/dev/null 2>err.txt || code=$?
[ $code = 1 ] && grep -q "cut.rtwm: .*weight bytes" err.txt || die "the bridge read cut.rtwm"
exit 0
