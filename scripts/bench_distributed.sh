#!/usr/bin/env bash
# Steps per second of `psp train` with 1 and 2 local ranks at the same job batch (issue 19,
# docs/distributed.md): on one machine 2 ranks cannot be faster (they share its cores); the
# difference is what the gradient exchange (c10d Gloo allreduce on 127.0.0.1) costs per step.
#   [EPOCHS=8] scripts/bench_distributed.sh DATA_DIR [HIDDEN [LAYERS [RUNS]]]
# DATA_DIR: a `psp synth` folder (e.g. scripts/train_models.sh's WORK/ra_real); the network is rv
# on its first 200 clips, 8 epochs, batch 8 on 1 rank (1 and 2 torch threads) vs 2 ranks x 4 (1
# thread each); the time waiting for the data is subtracted. Median of RUNS (default 3).
set -euo pipefail
cd "$(dirname "$0")/.."
DATA=${1:?usage: scripts/bench_distributed.sh DATA_DIR [HIDDEN [LAYERS [RUNS]]]}
HIDDEN=${2:-128}
LAYERS=${3:-2}
RUNS=${4:-3}
P=${PSP_BIN:-build/bin/psp}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
VAL="$T/val"
mkdir -p "$VAL"
# a 2-file validation set: the benchmark times training steps, not validation
find "$DATA" -name '*.npz' | sort | sed -n '1,2p' | xargs -I{} cp {} "$VAL/"
A=(--net rv --data "$DATA" --val "$VAL" --max-clips 200 --epochs "${EPOCHS:-8}" --hidden "$HIDDEN"
  --layers "$LAYERS" --val-clips 1 --val-frames 60)

# ms per step from rank 0's line "rv: N steps in S s, ...; ..., W s waiting for the readers"
ms_per_step() {
  sed -n 's/.*rv: \([0-9]*\) steps in \([0-9.]*\) s.*, \([0-9.]*\) s waiting for the readers.*/\1 \2 \3/p' "$1" |
    awk '{ printf "%.2f\n", ($2 - $3) * 1000 / $1 }'
}
median() { sort -n | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'; }

# runs: "1" = 1 rank 1 thread, "1t2" = 1 rank 2 threads (the cores 2 ranks use), "2" = 2 ranks
for run in 1 1t2 2; do
  : > "$T/ms$run"
  for ((k = 0; k < RUNS; k++)); do
    rm -rf "$T/out"
    case $run in
      1) "$P" train "${A[@]}" --threads 1 --batch 8 --out "$T/out" 2> "$T/log" > /dev/null ;;
      1t2) "$P" train "${A[@]}" --threads 2 --batch 8 --out "$T/out" 2> "$T/log" > /dev/null ;;
      2) MASTER_PORT=$((29600 + k)) PSP_BIN="$P" scripts/train_distributed.sh 2 "${A[@]}" \
        --threads 1 --batch 4 --out "$T/out" 2> "$T/log" > /dev/null ;;
    esac
    ms_per_step "$T/log" >> "$T/ms$run"
  done
done
m1=$(median < "$T/ms1")
m12=$(median < "$T/ms1t2")
m2=$(median < "$T/ms2")
echo "rv LSTM $LAYERS x $HIDDEN, job batch 8, median of $RUNS runs (ms per step: 1 rank $(paste -sd/ "$T/ms1"), 1 rank 2 threads $(paste -sd/ "$T/ms1t2"), 2 ranks $(paste -sd/ "$T/ms2"))"
awk -v a="$m1" -v c="$m12" -v b="$m2" 'BEGIN {
  printf "| ranks x torch threads | ms per step | steps per s |\n|---|---|---|\n"
  printf "| 1 x 1 (batch 8) | %.1f | %.1f |\n", a, 1000 / a
  printf "| 1 x 2 (batch 8) | %.1f | %.1f |\n", c, 1000 / c
  printf "| 2 x 1 (batch 4 each) | %.1f | %.1f |\n", b, 1000 / b
  printf "2 ranks against 1 rank on the same 2 cores: %+.1f ms per step\n", b - c }'
