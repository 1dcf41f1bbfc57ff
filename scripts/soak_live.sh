#!/usr/bin/env bash
# Accelerated soak of live streaming (issue 8): one hour of sensor data (the demo recording sent
# 373 times back to back, 5 % loss, 10 ms jitter) streamed over loopback UDP at 10x real rate into
# psp live with VMC output; the status line (every 10 s of wall time) logs resident memory, the
# summary compares memory after warm-up with the end. About 6 minutes.
# Usage: scripts/soak_live.sh [PSP_BINARY] [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
PSP=${1:-build/bin/psp} OUT=${2:-out/soak}
mkdir -p "$OUT"
PORT=$((20000 + RANDOM % 30000))
"$PSP" live --source udp:$PORT --height 114 --age 5.4 --sex f --vmc 127.0.0.1:39539 --idle-stop 2 --status 10 --json \
  > "$OUT/summary.json" 2> "$OUT/status.log" < /dev/null &
LIVE=$!
sleep 0.5
"$PSP" send samples/demo_child.npz --to udp:127.0.0.1:$PORT --speed 10 --repeat 373 --loss 0.05 --jitter 10 --per-frame
wait $LIVE
tr '\r' '\n' < "$OUT/status.log" | grep -E "MB" | awk 'NR % 3 == 1' | tail -n 15
cat "$OUT/summary.json"
