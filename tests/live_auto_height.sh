#!/usr/bin/env bash
# issue 18 on the CLI: psp live --height auto while psp send streams a recording over loopback.
# The stature the sensors show must become confident and the tracker switch to it within 20 s of
# stream, near the wearer's own (the recording names it), and the switch must not make the output
# jump: the root's and the pose's step at the switch frame stay within the stream's usual steps.
set -euo pipefail
PSP=$1 SAMPLE=$2 OUT=$3
mkdir -p "$OUT"
PORT=$((20000 + RANDOM % 30000))
"$PSP" live --source udp:$PORT --height auto --record "$OUT/live" --idle-stop 1.5 --status 0 --json > "$OUT/live.json" 2> "$OUT/live.err" < /dev/null &
LIVE=$!
sleep 0.5
"$PSP" send "$SAMPLE" --to udp:127.0.0.1:$PORT --speed 4 --seed 5
wait $LIVE
cat "$OUT/live.json"
grep -q '"nonfinite_out": 0' "$OUT/live.json"
/usr/bin/python3 - "$OUT/live.json" "$OUT/live.npz" "$SAMPLE" <<'PY'
import json, sys
import numpy as np
s = json.load(open(sys.argv[1]))
rec = np.load(sys.argv[3])
true_m = float(rec['height_m'][0])
t = s['body_switch_s']
assert 0 <= t <= 20, f'no switch within 20 s of stream (body_switch_s {t})'
err = abs(s['estimated_height_m'] - true_m)
assert err <= 3 * s['estimated_sigma_m'] + 0.01, f'estimate {s["estimated_height_m"]:.3f} m +- {s["estimated_sigma_m"]:.3f} vs wearer {true_m:.3f} m'
d = np.load(sys.argv[2])
trans, poses = d['trans'], d['poses'].reshape(len(d['trans']), 24, 3)
k = int(round(t * 60))
step = np.linalg.norm(np.diff(trans[:, [0, 2]], axis=0), axis=1)  # horizontal root steps, m
def mats(aa):  # axis-angle (..., 3) -> rotation matrices (..., 3, 3)
    th = np.linalg.norm(aa, axis=-1, keepdims=True)
    k = aa / np.maximum(th, 1e-12)
    K = np.zeros(aa.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -k[..., 2], k[..., 1], -k[..., 0]
    K = K - np.swapaxes(K, -1, -2)
    th = th[..., None]
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K
R = mats(poses)
rel = np.einsum('tjba,tjbc->tjac', R[:-1], R[1:])                  # R_t^T R_t+1 per joint
cos = np.clip((np.trace(rel, axis1=-2, axis2=-1) - 1) / 2, -1, 1)
pose_step = np.arccos(cos).max(axis=1)                            # largest joint turn per frame, rad
near = slice(max(k - 3, 0), k + 3)
usual_t, usual_p = np.percentile(step, 99), np.percentile(pose_step, 99)
print(f'switch at {t:.1f} s (frame {k}): estimate {s["estimated_height_m"]*100:.1f} +- {s["estimated_sigma_m"]*100:.1f} cm, wearer {true_m*100:.1f} cm; '
      f'root step there {step[near].max()*100:.2f} cm (p99 {usual_t*100:.2f}), pose step {pose_step[near].max():.3f} rad (p99 {usual_p:.3f})')
assert step[near].max() <= max(1.5 * usual_t, 0.02), 'the root jumps at the switch'
assert pose_step[near].max() <= max(1.5 * usual_p, 0.05), 'the pose jumps at the switch'
print('auto height: switched without a jump')
PY
