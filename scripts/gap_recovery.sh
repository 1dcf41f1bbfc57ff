#!/usr/bin/env bash
# How fast a model set forgets a lost sensor (docs/live.md "Measured"): tests/live_loopback.sh's
# stream (the demo recording at 4x, 5 % loss, 25 ms jitter, the left shank lost 3-4 s) into psp live
# with these networks, against offline psp track with them: psp diff outside 3-7 s,
# inside 4-7 s (the three seconds after the gap) and from 7 s on.
#   [SEED=3] scripts/gap_recovery.sh [MODELS (default models/)] [OUT]   (SEED: psp send's loss and jitter)
set -euo pipefail
cd "$(dirname "$0")/.."
PSP=${PSP_BIN:-build/bin/psp} M=${1:-models} OUT=${2:-${PSP_CACHE_DIR:-$HOME/.cache/psp}/gap_recovery} SAMPLE=samples/demo_child.npz
mkdir -p "$OUT"
PORT=$((20000 + RANDOM % 30000))
$PSP track $SAMPLE --models $M --height 114 --age 5.4 --sex f --start standing --out "$OUT/offline.npz" > /dev/null 2>&1
$PSP live --models $M --source udp:$PORT --height 114 --age 5.4 --sex f --record "$OUT/live" --idle-stop 1.5 --status 0 --json > "$OUT/live.json" 2> "$OUT/live.err" < /dev/null &
LIVE=$!
sleep 0.5
$PSP send $SAMPLE --to udp:127.0.0.1:$PORT --speed 4 --loss 0.05 --jitter 25 --drop left_lower_leg:3:4 --seed "${SEED:-3}" > /dev/null 2>&1
wait $LIVE
echo "outside 3-7 s: $($PSP diff "$OUT/live.npz" "$OUT/offline.npz" --exclude 3:7 2>&1 | tail -1)"
echo "recovery 4-7 s: $($PSP diff "$OUT/live.npz" "$OUT/offline.npz" --exclude 0:4 --exclude 7:100 2>&1 | tail -1)"
echo "from 7 s: $($PSP diff "$OUT/live.npz" "$OUT/offline.npz" --exclude 0:7 2>&1 | tail -1)"
