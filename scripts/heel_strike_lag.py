#!/usr/bin/python3
# Foot-contact timing on a real walk without contact labels (issue 14): heel strikes from the
# calibrated shank gyroscopes (after each forward swing, the first turn-back of the shank about its
# knee axis: the heel lands) against the contact onsets psp track predicted (--csv).
#   psp calibrate RAW.npz --stand auto --out CAL.json --apply CALIBRATED.npz
#   psp track RAW.npz --calibration CAL.json --height CM --start standing --out T.npz --csv T.csv
#   scripts/heel_strike_lag.py CALIBRATED.npz T.csv
# Prints each matched heel strike's lag (contact onset - heel strike, ms; + = late).
#   scripts/heel_strike_lag.py --synth SYNTH_DIR [PSP_BINARY [--lower-body]]
# checks the detector itself: the same rule on the forward walks of a psp synth folder against
# their contact labels (heel or toe point slow and near the floor, docs/synth.md), so that a lag on
# the real walk is the network's, not the detector's (session 9: median 0 ms on val_adult); with
# PSP_BINARY, psp track's contact onsets on those walks (--lower-body: as the x-IMU3 set, without
# the forearm and head sensors).
import numpy as np, csv, json, os, sys
fps = 60.0


def heel_strikes(wx):
    # forward swing: strongly negative wx (about the body's right); heel strike: the first local
    # maximum after a swing peak (the shank stops and turns back as the heel lands)
    hs, t = [], 1
    while t < len(wx) - 1:
        if wx[t] < -2.0 and wx[t] <= wx[t-1] and wx[t] <= wx[t+1]:  # swing peak
            u = t + 1
            while u < len(wx) - 1 and not (wx[u] >= wx[u-1] and wx[u] >= wx[u+1] and wx[u] > -0.5):
                u += 1
            hs.append(u); t = u + 10
        else:
            t += 1
    return hs


def onsets(p):
    return [t for t in range(1, len(p)) if p[t] >= 0.5 and p[t-1] < 0.5]


def match(hs, on):  # (heel strike, lag in frames) of each strike with an onset -0.5 s..+1 s from it
    out = []
    for h in hs:
        near = [o for o in on if -30 <= o - h <= 60]
        if near: out.append((h, min(near, key=lambda o: abs(o - h)) - h))
    return out


def knee_axis_rate(R_mb, w_m):  # the angular velocity about the bone's x (left) axis
    return np.einsum('tji,tj->ti', R_mb, w_m)[:, 0]


def quat_to_R(q):
    a, b, c, e = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack([np.stack([1-2*(c*c+e*e), 2*(b*c-a*e), 2*(b*e+a*c)], -1),
                     np.stack([2*(b*c+a*e), 1-2*(b*b+e*e), 2*(c*e-a*b)], -1),
                     np.stack([2*(b*e-a*c), 2*(c*e+a*b), 1-2*(b*b+c*c)], -1)], -2)


def real(calibrated, track_csv):
    d = np.load(calibrated)
    R, w = quat_to_R(d['ori']), d['gyro']
    rows = list(csv.DictReader(open(track_csv)))
    res = []
    for side, s_idx, key in [('left', 2, 'contact_prob_l'), ('right', 3, 'contact_prob_r')]:
        hs = heel_strikes(knee_axis_rate(R[:, s_idx], w[:, s_idx]))
        on = onsets(np.array([float(r[key]) for r in rows]))
        res += [(side, h, lag) for h, lag in match(hs, on)]
        print(side, 'heel strikes', len(hs), 'contact onsets', len(on))
    lags = np.array([r[2] for r in res]) * 1000 / fps
    print('matched', len(lags), 'lag ms mean %.0f median %.0f' % (lags.mean(), np.median(lags)) if len(lags) else '')
    print(' '.join('%s@%.2fs:%+.0f' % (r[0][0], r[1] / fps, r[2] * 1000 / fps) for r in res))


def rotation_to_quat(R):  # (..., 3, 3) -> (..., 4) w, x, y, z
    t = R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2]
    w = np.sqrt(np.maximum(0, 1 + t)) / 2
    x = np.sqrt(np.maximum(0, 1 + R[..., 0, 0] - R[..., 1, 1] - R[..., 2, 2])) / 2 * np.sign(R[..., 2, 1] - R[..., 1, 2])
    y = np.sqrt(np.maximum(0, 1 - R[..., 0, 0] + R[..., 1, 1] - R[..., 2, 2])) / 2 * np.sign(R[..., 0, 2] - R[..., 2, 0])
    z = np.sqrt(np.maximum(0, 1 - R[..., 0, 0] - R[..., 1, 1] + R[..., 2, 2])) / 2 * np.sign(R[..., 1, 0] - R[..., 0, 1])
    return np.stack([w, x, y, z], -1)


def tracked_contacts(z, psp, lower_body):  # psp track on the clip's sensors: (left, right) probs
    import subprocess, tempfile
    ori, acc, gyro = rotation_to_quat(z['tgt_imu_ori']), z['tgt_imu_acc'].copy(), z['tgt_imu_gyro'].copy()
    if lower_body:  # the x-IMU3 set: no forearms, no head
        for a in (ori, acc, gyro): a[:, [0, 1, 4]] = np.nan
    with tempfile.TemporaryDirectory() as d:
        rec, out = os.path.join(d, 'rec.npz'), os.path.join(d, 'out')
        np.savez(rec, fps=np.array([fps]), ori=ori.astype(np.float32), acc=acc.astype(np.float32),
                 gyro=gyro.astype(np.float32))
        subprocess.run([psp, 'track', rec, '--height', '%.1f' % (100 * float(z['tgt_height'][0])),
                        '--start', 'standing', '--out', out + '.npz', '--csv', out + '.csv'],
                       check=True, capture_output=True)
        rows = list(csv.DictReader(open(out + '.csv')))
    return [np.array([float(r[k]) for r in rows]) for k in ('contact_prob_l', 'contact_prob_r')]


def synth(folder, psp=None, lower_body=False):
    m = json.load(open(os.path.join(folder, 'manifest.json')))
    lags, clips = [], 0
    for s in m['sequences']:
        src = os.path.basename(s['source'])
        if 'back' in src or not any(k in src for k in ['_walk_', '_walk-', 'walking']): continue
        f = s['npz'] if os.path.isabs(s['npz']) else os.path.join(folder, s['npz'])
        z = np.load(f)
        clips += 1
        probs = tracked_contacts(z, psp, lower_body) if psp else None
        for k, (s_idx, cols) in enumerate([(2, (0, 1)), (3, (2, 3))]):  # shank, heel / toe labels
            hs = heel_strikes(knee_axis_rate(z['tgt_imu_ori'][:, s_idx], z['tgt_imu_gyro'][:, s_idx]))
            label = (z['contact'][:, cols[0]] | z['contact'][:, cols[1]]).astype(float)
            lags += [lag for _, lag in match(hs, onsets(probs[k] if psp else label))]
    if not lags: sys.exit(folder + ': no forward walk with a heel strike')
    l = np.array(lags) * 1000 / fps
    what = 'psp track%s onset' % (' (lower body only)' if lower_body else '') if psp else 'label onset'
    print('%s: %d forward walks, %d heel strikes matched; %s - gyro heel strike: median %.0f ms, '
          'mean %.0f, quartiles %.0f / %.0f' % (folder, clips, len(l), what, np.median(l), l.mean(),
                                                *np.percentile(l, [25, 75])))


if len(sys.argv) >= 3 and sys.argv[1] == '--synth':
    # --synth DIR [PSP_BINARY [--lower-body]]: with a binary, psp track's onsets instead of labels
    synth(sys.argv[2], sys.argv[3] if len(sys.argv) > 3 else None, '--lower-body' in sys.argv[4:])
elif len(sys.argv) == 3:
    real(sys.argv[1], sys.argv[2])
else:
    sys.exit(__doc__ or 'usage: heel_strike_lag.py CALIBRATED.npz TRACK.csv | --synth SYNTH_DIR')
