#!/usr/bin/env bash
# The paper's Tables 1 and 2 for PSP and its baselines (issue 7): test sets synthesized from the
# test split (never seen in training) with realistic sensor noise, in paper mode (the template
# scaled) and realistic mode (MPFB2 bodies of that age), then `psp eval` on each.
#   scripts/eval_tables.sh [WORK_DIR (default ~/.cache/psp/eval)] [MODELS (default models/)]
# Writes WORK_DIR/tables.md, tables.json and tables.csv.
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$(pwd)
W=${1:-${PSP_CACHE_DIR:-$HOME/.cache/psp}/eval}
M=$(realpath -m "${2:-models}")
P=$(realpath "${PSP_BIN:-$REPO/build/bin/psp}")  # PSP_BIN: a copy, so a rebuild cannot race a run
DATA=${PSP_DATA_DIR:-$(realpath -m "$REPO/../shared/data")}
A=$DATA/mocap
mkdir -p "$W"
cd "$W"
synth() {  # OUT ARGS...: skipped when OUT/manifest.json exists
  local out=$1; shift
  [ -f "$out/manifest.json" ] || "$P" synth --data "$DATA" --out "$out" --split test --noise realistic "$@"
}
DANCE=$A/cmu-iclone-subjects-01-07.tar.xz            # the test split keeps only subject 5 (dance)
BANDAI="$A/bandai-namco-1.tar.xz $A/bandai-namco-2.tar.xz"
HDM=$A/hdm05-cuts.tar.xz                             # the test split keeps actor tr
synth child_dance_paper --motions $DANCE --bodies 4 --mode paper --height-range 100 120 --seed 51
synth child_dance_real --motions $DANCE --bodies 4 --mode realistic --age-range 4 7 --seed 52
synth child_bandai_paper --motions $BANDAI --bodies 1 --mode paper --height-range 100 120 --seed 53
synth child_bandai_real --motions $BANDAI --bodies 1 --mode realistic --age-range 4 7 --seed 54
synth h153_paper --motions $BANDAI $HDM --bodies 1 --mode paper --height-range 153 153 --seed 55
synth h153_real --motions $BANDAI $HDM --bodies 1 --mode realistic --age-range 11.5 12.5 --seed 56
synth adult_paper --motions $BANDAI $HDM --bodies 1 --mode paper --height-range 165 190 --seed 57
synth adult_real --motions $BANDAI $HDM --bodies 1 --mode realistic --age-range 20 60 --seed 58
"$P" eval --models "$M" --methods pip,pnp,pnp+r,psp --ablations ${EVAL_ARGS:-} \
  --data child_dance_paper child_dance_real child_bandai_paper child_bandai_real h153_paper h153_real adult_paper adult_real \
  --json tables.json --csv tables.csv --plots plots | tee tables.md
echo "tables in $W/tables.md"
