#!/usr/bin/env bash
# The shape network (issue 18, docs/shape.md): series of one body (40 s of train-split clips each,
# paper and realistic bodies, realistic sensor noise), then `psp train --net shape` on them.
# Resumable like scripts/train_models.sh (finished folders kept, the network continues from its
# checkpoint). Not part of the shipped set yet.
#   scripts/train_shape.sh [WORK_DIR (default ~/.cache/psp/shape-series)] [OUT_DIR (default WORK/net)]
# Environment: PSP_DATA_DIR (default ../shared/data), EPOCHS (default 40), PSP_BIN.
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$(pwd)
W=${1:-${PSP_CACHE_DIR:-$HOME/.cache/psp}/shape-series}
OUT=$(realpath -m "${2:-$W/net}")
P=$(realpath "${PSP_BIN:-build/bin/psp}")
DATA=${PSP_DATA_DIR:-$(realpath -m "$REPO/../shared/data")}
A=$DATA/mocap
ALL=("$A/bandai-namco-1.tar.xz" "$A/hdm05-cuts.tar.xz" "$A/cmu-iclone-subjects-01-07.tar.xz"
  "$A/cmu-prediction.tar.xz" "$A/deepmimic-skills.tar.xz" "$A/ase-reallusion-sword-shield.tar.xz"
  "$A/bandai-namco-2.tar.xz")
mkdir -p "$W"
cd "$W"
series() {  # OUT ARGS...: skipped when OUT/manifest.json exists
  local out=$1; shift
  [ -f "$out/manifest.json" ] || "$P" synth --data "$DATA" --motions "${ALL[@]}" --series 40 \
    --noise realistic --threads 1 --out "$out" "$@"
}
series train_paper --split train --bodies 800 --mode paper --speed-range 0.8 1.25 --seed 81
series train_real --split train --bodies 800 --mode realistic --speed-range 0.8 1.25 --seed 82
series val_paper --split val --bodies 100 --mode paper --seed 83
series val_real --split val --bodies 100 --mode realistic --seed 84
"$P" train --net shape --data train_paper train_real --val val_real --out "$OUT" --resume \
  --epochs "${EPOCHS:-40}" --lr 2e-3 --lr-final 2e-4 --hidden 128 --window 600 --batch 16 \
  --val-clips 100
echo "shape network in $OUT"
