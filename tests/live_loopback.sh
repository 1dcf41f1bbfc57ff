#!/usr/bin/env bash
# The live issue's loopback acceptance test on the CLI: psp send streams the demo recording with 5 %
# loss, 25 ms jitter (reordering) and the left shank missing for 1 s into psp live; its recording
# must match offline psp track outside the gap and its three seconds of recovery (docs/live.md).
set -euo pipefail
PSP=$1 SAMPLE=$2 OUT=$3
mkdir -p "$OUT"
PORT=$((20000 + RANDOM % 30000))
"$PSP" track "$SAMPLE" --height 114 --age 5.4 --sex f --start standing --out "$OUT/offline.npz" > /dev/null 2>&1
"$PSP" live --source udp:$PORT --height 114 --age 5.4 --sex f --record "$OUT/live" --idle-stop 1.5 --status 0 --json > "$OUT/live.json" 2> "$OUT/live.err" < /dev/null &
LIVE=$!
sleep 0.5
"$PSP" send "$SAMPLE" --to udp:127.0.0.1:$PORT --speed 4 --loss 0.05 --jitter 25 --drop left_lower_leg:3:4 --seed 3
wait $LIVE
cat "$OUT/live.json"
grep -q '"nonfinite_out": 0' "$OUT/live.json"
# the recording names its real wearer (it was always a male of unknown age)
/usr/bin/python3 -c "import numpy as np, sys; d = np.load(sys.argv[1]); assert str(d['gender']) == 'female' and abs(float(d['age'][0]) - 5.4) < 1e-4, (d['gender'], d['age'])" "$OUT/live.npz"
"$PSP" diff "$OUT/live.npz" "$OUT/offline.npz" --exclude 3:7 --max-mean-deg 0.35 --max-p95-deg 1.0
