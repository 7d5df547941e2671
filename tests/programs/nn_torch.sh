# PyTorch builds the same network, loads .rtwm files (written by rtw-train and by PyTorch
# itself) and its forward output matches rtw-cnn to 1e-5 (tools/dev/rtwm_torch.py). Skipped (77)
# where torch does not import.
source "$RTW_SOURCE/tests/programs/lib.sh"
/usr/bin/python3 -c 'import torch' 2>/dev/null || exit 77
T="$RTW_SOURCE/tools/dev/rtwm_torch.py"
"$RTW_SOURCE/tools/dev/make_nn_demo.py" --seconds 1.5 --seed 3 |
  rtw-convert --from csv --rate 2667 --units 'm/s^2 m' -o d.rtw
check rtw-train --train d.rtw --val d.rtw --encoder 6:5:1,6:5:2,1:5:1 --decoder 6:5:1,1:5:3 \
  --window 512 --batch 4 --epochs 2 --activation gelu -o trained.rtwm
for act in tanh relu elu; do check "$T" random --activation $act --seed 4 -o torch_$act.rtwm; done
check "$T" check trained.rtwm torch_tanh.rtwm torch_relu.rtwm torch_elu.rtwm --bin "$RTW_BIN"
# A damaged PyTorch-written file is refused by rtw-cnn too (the two writers agree on the checksum).
head -c -4 torch_tanh.rtwm >cut.rtwm
fails 1 "truncated model file" rtw-cnn --model cut.rtwm --encode -i d.rtw
exit 0
