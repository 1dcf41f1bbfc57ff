#!/usr/bin/env bash
# Reproduces the shipped model set (models/, docs/model-card.md): synthesizes the training and
# validation data from ../shared/data, then trains R_a, R_v, the PNP-style and the PIP-style
# estimator, and the stature estimate (kinematic network + calibration) on 2 CPU cores.
# Resumable: run it again after an interruption (finished data folders and networks are kept, the
# current network continues from its last epoch checkpoint).
#   scripts/train_models.sh [WORK_DIR (default ~/.cache/psp/train-v2)] [MODEL_DIR (default models)]
# v2 (issue 14): the relabelled retargeting, the three converted sets (CMU-prediction, DeepMimic,
# Reallusion) and 12 CMU dance trials in training, mirrored copies and playback speed 0.8-1.25x
# for the estimators. A v1 work folder (different labels and split) must not be reused.
# Environment: PSP_DATA_DIR (default ../shared/data), EPOCHS (estimators, default 15), PSP_BIN.
set -euo pipefail
cd "$(dirname "$0")/.."
REPO=$(pwd)
W=${1:-${PSP_CACHE_DIR:-$HOME/.cache/psp}/train-v2}
M=$(realpath -m "${2:-models}")
E=${EPOCHS:-15}
P=$(realpath "${PSP_BIN:-build/bin/psp}")  # PSP_BIN: a copy, so a rebuild cannot race a running job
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
NEW=("$A/cmu-prediction.tar.xz" "$A/deepmimic-skills.tar.xz" "$A/ase-reallusion-sword-shield.tar.xz")
AUG=(--mirror --speed-range 0.8 1.25)
synth ra_paper --motions "$B1" "$H" "$CMU" "${NEW[@]}" --split train --bodies 3 --mode paper --noise realistic --seed 11
synth ra_real --motions "$B1" "$H" "$CMU" "${NEW[@]}" --split train --bodies 2 --mode realistic --noise realistic --seed 12
synth ra_b2 --motions "$B2" --split train --bodies 1 --mode paper --noise realistic --seed 13
synth est --motions "$B1" "$H" "$CMU" "${NEW[@]}" "$B2" --split train --bodies 1 --mode paper --height-range 176.8 176.8 --noise realistic --seed 21 "${AUG[@]}"
synth val_child_paper --motions "$B1" "$H" "$CMU" "${NEW[@]}" "$B2" --split val --bodies 2 --mode paper --height-range 88 124 --noise realistic --seed 31
synth val_child_real --motions "$B1" "$H" "$CMU" "${NEW[@]}" "$B2" --split val --bodies 2 --mode realistic --age-range 3 8 --noise realistic --seed 32
synth val_adult --motions "$B1" "$H" "$CMU" "${NEW[@]}" "$B2" --split val --bodies 1 --mode paper --height-range 176.8 176.8 --noise realistic --seed 33
# (session 11) the val clips that are not Bandai, on children: harder motion, for choices about translation (docs/tracker.md)
synth val_wide --motions "$H" "$CMU" "${NEW[@]}" --split val --bodies 4 --mode paper --height-range 100 120 --noise realistic --seed 41
"$P" train --net ra --data ra_paper ra_real ra_b2 --val val_child_paper --out "$M" --hidden 256 --epochs 24 --lr 2e-3 --lr-final 1e-4 --threads 1 --resume
"$P" train --net rv --data ra_paper ra_real ra_b2 --val val_child_paper --out "$M" --epochs 20 --lr 2e-3 --resume
# the PNP-style estimator at 3 x 256 (the size study, docs/tracker.md: better tracking on val than
# 2 x 128, 0.95 ms per psp frame); one thread per job: the other core is free for a second one
PNP_NET=(--net pnp --val val_adult --hidden 256 --layers 3 --threads 1 --resume)  # --data apart: a step can read other data
PNP=("${PNP_NET[@]}" --data est)
S1=$W/pnp_stage1
"$P" train "${PNP[@]}" --out "$S1" --epochs "$E" --lr 2e-3
# then ten more epochs from those checkpoints at a decaying learning rate (the schedule 5e-4 ->
# 1e-4 over 25 epochs, so 1.8e-4 -> 1e-4 from epoch 16; the constant 2e-3 leaves the val error
# noisy: joint MSE 3.5e-4 -> 1.8e-4, docs/model-card.md) for every network but fict (stage 1's:
# its fine-tune was not tried); a network already (being) fine-tuned is kept
[ -f "$M/pnp_fict.json" ] || cp "$S1/pnp_fict".{npz,json} "$M/"
for n in leaf joint rot vel contact; do
  [ -f "$M/pnp_$n.json" ] || [ -f "$M/pnp_$n.ckpt" ] || cp "$S1/pnp_$n.ckpt" "$M/"
done
"$P" train "${PNP[@]}" --out "$M" --epochs $((E + 10)) --lr 5e-4 --lr-final 1e-4
# (session 16) the velocity network from scratch, reading the estimator's own pose estimates in
# place of the truth (psp train --upstream, docs/nn.md; session 11: val translation 12.5 -> 12.2
# cm/m as a fine-tune), with the 12 train dance trials oversampled (16 bodies each, mirrored,
# 0.8-1.25x, turned: est_dance, ~46 min of motion beside est's); 30 epochs. Session 15 showed
# that from scratch this data generalises more than as a fine-tune (an unseen dance val set
# 24.5 -> 19.0 cm/m); the stages' velocity network above is replaced (docs/tracker.md, "Dance-like
# motion for the velocity network")
synth est_dance --motions "$CMU" --clips '005_*' --split train --bodies 16 --mode paper --height-range 176.8 176.8 --noise realistic --seed 71 "${AUG[@]}" --random-heading
VD=$W/vel_dance
mkdir -p "$VD"
for n in fict leaf joint rot contact; do cp "$M/pnp_$n".{npz,json} "$VD/"; done
"$P" train "${PNP_NET[@]}" --data est est_dance --upstream "$M" --upstream-gain 1 --out "$VD" --epochs 30 --lr 2e-3 --lr-final 5e-5
cp "$VD/pnp_vel".{npz,json} "$M/"
"$P" train --net pip --data est --val val_adult --out "$M" --epochs "$E" --lr 2e-3 --resume
for v in val_child_paper val_child_real; do "$P" net-eval --models "$M" --data $v --nets ra,rv --json "$M/eval_$v.json" > /dev/null; done
"$P" net-eval --models "$M" --data val_adult --nets pnp,pip --json "$M/eval_val_adult.json" > /dev/null
# the stature from the sensors (issue 18, docs/shape.md): the kinematic networks (25 epochs on the
# estimators' data, then six more with every train clip once more at 0.5-1.7x tempo: a slow
# wearer was taken for a small one, docs/shape.md "Tempo"), then their calibration on series of
# one body (40 s of train-split clips each; val series score the fit)
ALL=("$B1" "$H" "$CMU" "${NEW[@]}" "$B2")
synth kin_speed --motions "${ALL[@]}" --split train --bodies 1 --mode realistic --age-range 3 60 --noise realistic --speed-range 0.5 1.7 --seed 89
# and (session 10) four more with every train clip once more at its body's natural tempo (a child
# steps faster: psp synth --froude, docs/synth.md), from the stage-2 weights at a low rate
synth kin_froude --motions "${ALL[@]}" --split train --bodies 1 --mode realistic --age-range 3 60 --noise realistic --speed-range 0.8 1.25 --froude --seed 90
KIN=(--val val_child_real --lr 2e-3 --lr-final 1e-4 --threads 1 --resume)
KIN3=(--net kin --data est ra_real ra_paper kin_speed kin_froude --val val_child_real --lr 2e-4 --lr-final 1e-4 --epochs 4 --threads 1 --resume)
"$P" train --net kin --data est ra_real ra_paper --out kin_stage1 --epochs 25 "${KIN[@]}"
mkdir -p kin_stage2
[ -f kin_stage2/kin.json ] || [ -f kin_stage2/kin.ckpt ] || cp kin_stage1/kin.ckpt kin_stage2/
"$P" train --net kin --data est ra_real ra_paper kin_speed --out kin_stage2 --epochs 31 "${KIN[@]}"
"$P" train "${KIN3[@]}" --init kin_stage2 --out "$M"
# a second one trained on the compared band (its errors partly independent of the first's: the
# estimate averages the two networks' features); psp train names it kin, so it trains apart
if [ ! -f "$M/kin_band.json" ]; then
  "$P" train --net kin --kin-band 0.3 1.0 --data est ra_real ra_paper --out kin_band_stage1 --epochs 25 "${KIN[@]}"
  mkdir -p kin_band_stage2
  [ -f kin_band_stage2/kin.json ] || [ -f kin_band_stage2/kin.ckpt ] || cp kin_band_stage1/kin.ckpt kin_band_stage2/
  "$P" train --net kin --kin-band 0.3 1.0 --data est ra_real ra_paper kin_speed --out kin_band_stage2 --epochs 31 "${KIN[@]}"
  "$P" train "${KIN3[@]}" --kin-band 0.3 1.0 --init kin_band_stage2 --out kin_band
  cp kin_band/kin.npz "$M/kin_band.npz"; cp kin_band/kin.json "$M/kin_band.json"
fi
# the calibration's series: the clips' own timing and (session 10) each body at its natural tempo
synth series_train_paper --motions "${ALL[@]}" --split train --series 40 --bodies 800 --mode paper --noise realistic --speed-range 0.8 1.25 --seed 81 --threads 1
synth series_train_real --motions "${ALL[@]}" --split train --series 40 --bodies 800 --mode realistic --noise realistic --speed-range 0.8 1.25 --seed 82 --threads 1
synth fseries_train_paper --motions "${ALL[@]}" --split train --series 40 --bodies 800 --mode paper --noise realistic --speed-range 0.8 1.25 --froude --seed 181 --threads 1
synth fseries_train_real --motions "${ALL[@]}" --split train --series 40 --bodies 800 --mode realistic --noise realistic --speed-range 0.8 1.25 --froude --seed 182 --threads 1
synth series_val_paper --motions "${ALL[@]}" --split val --series 40 --bodies 100 --mode paper --noise realistic --seed 83 --threads 1
synth series_val_real --motions "${ALL[@]}" --split val --series 40 --bodies 100 --mode realistic --noise realistic --seed 84 --threads 1
# float16 weights: half the size, the same scores (docs/model-card.md); before the fit, so the
# calibration is fitted on the kinematic network as shipped
"$P" shrink-models "$M"
"$P" shape-fit --models "$M" --nets kin,kin_band --segment 3 --segment-power 16 --data series_train_paper series_train_real fseries_train_paper fseries_train_real --val series_val_paper series_val_real > "$M/shape_fit.txt"
echo "models in $M"
