#!/usr/bin/env bash
# Reproduces the shipped model set (models/, docs/model-card.md): synthesizes the training and
# validation data from ../shared/data, then trains R_a, R_v, the PNP-style and the PIP-style
# estimator on 2 CPU cores. Resumable: run it again after an interruption (finished data folders
# and networks are kept, the current network continues from its last epoch checkpoint).
#   scripts/train_models.sh [WORK_DIR (default ~/.cache/psp/train)] [MODEL_DIR (default models)]
# Environment: PSP_DATA_DIR (default ../shared/data), EPOCHS (estimators, default 30).
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$(pwd)
W=${1:-${PSP_CACHE_DIR:-$HOME/.cache/psp}/train}
M=$(realpath -m "${2:-models}")
E=${EPOCHS:-30}
P=$(realpath build/bin/psp)
mkdir -p "$W" "$M"
cd "$W"
DATA=${PSP_DATA_DIR:-$(realpath -m "$REPO/../shared/data")}
synth() {  # OUT ARGS...: skipped when OUT/manifest.json exists
  local out=$1; shift
  [ -f "$out/manifest.json" ] || "$P" synth --data "$DATA" --out "$out" "$@"
}
echo "motion data: $DATA (archives unpacked once into psp's cache)"
A=$DATA/mocap
B1=$A/bandai-namco-1.tar.xz; B2=$A/bandai-namco-2.tar.xz; H=$A/hdm05-cuts.tar.xz; CMU=$A/cmu-iclone-subjects-01-07.tar.xz
synth ra_paper --motions "$B1" "$H" "$CMU" --split train --bodies 3 --mode paper --noise realistic --seed 11
synth ra_real --motions "$B1" "$H" "$CMU" --split train --bodies 2 --mode realistic --noise realistic --seed 12
synth ra_b2 --motions "$B2" --split train --bodies 1 --mode paper --noise realistic --seed 13
synth est --motions "$B1" "$H" "$CMU" "$B2" --split train --bodies 1 --mode paper --height-range 176.8 176.8 --noise realistic --seed 21
synth val_child_paper --motions "$B1" "$H" "$B2" --split val --bodies 2 --mode paper --height-range 88 124 --noise realistic --seed 31
synth val_child_real --motions "$B1" "$H" "$B2" --split val --bodies 2 --mode realistic --age-range 3 8 --noise realistic --seed 32
synth val_adult --motions "$B1" "$H" "$B2" --split val --bodies 1 --mode paper --height-range 176.8 176.8 --noise realistic --seed 33
"$P" train --net ra --data ra_paper ra_real ra_b2 --val val_child_paper --out "$M" --epochs 20 --lr 2e-3 --resume
"$P" train --net rv --data ra_paper ra_real ra_b2 --val val_child_paper --out "$M" --epochs 20 --lr 2e-3 --resume
"$P" train --net pnp --data est --val val_adult --out "$M" --epochs "$E" --lr 2e-3 --resume
"$P" train --net pip --data est --val val_adult --out "$M" --epochs "$E" --lr 2e-3 --resume
for v in val_child_paper val_child_real; do "$P" net-eval --models "$M" --data $v --nets ra,rv --json "$M/eval_$v.json" > /dev/null; done
"$P" net-eval --models "$M" --data val_adult --nets pnp,pip --json "$M/eval_val_adult.json" > /dev/null
echo "models in $M"
