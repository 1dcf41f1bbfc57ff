#!/usr/bin/python3
# Foot-contact timing on a real walk without contact labels (issue 14): heel strikes from the
# calibrated shank gyroscopes (after each forward swing, the first turn-back of the shank about its
# knee axis: the heel lands) against the contact onsets psp track predicted (--csv).
#   psp calibrate RAW.npz --stand auto --out CAL.json --apply CALIBRATED.npz
#   psp track RAW.npz --calibration CAL.json --height CM --start standing --out T.npz --csv T.csv
#   scripts/heel_strike_lag.py CALIBRATED.npz T.csv
# Prints each matched heel strike's lag (contact onset - heel strike, ms; + = late).
import numpy as np, csv, sys
d = np.load(sys.argv[1]); q = d['ori']; w = d['gyro']
def R(qq):
    a, b, c, e = qq
    return np.array([[1-2*(c*c+e*e), 2*(b*c-a*e), 2*(b*e+a*c)], [2*(b*c+a*e), 1-2*(b*b+e*e), 2*(c*e-a*b)], [2*(b*e-a*c), 2*(c*e+a*b), 1-2*(b*b+c*c)]])
rows = list(csv.DictReader(open(sys.argv[2])))
fps = 60.0
res = []
for side, s_idx, key in [('left', 2, 'contact_prob_l'), ('right', 3, 'contact_prob_r')]:
    wx = np.array([(R(q[t, s_idx]).T @ w[t, s_idx])[0] for t in range(len(q))])
    # forward swing: strongly negative wx (about the body's right); heel strike: the first local
    # maximum after a swing peak (the shank stops and turns back as the heel lands)
    hs = []
    t = 1
    while t < len(wx) - 1:
        if wx[t] < -2.0 and wx[t] <= wx[t-1] and wx[t] <= wx[t+1]:  # swing peak
            u = t + 1
            while u < len(wx) - 1 and not (wx[u] >= wx[u-1] and wx[u] >= wx[u+1] and wx[u] > -0.5):
                u += 1
            hs.append(u); t = u + 10
        else:
            t += 1
    p = np.array([float(r[key]) for r in rows])
    onsets = [t for t in range(1, len(p)) if p[t] >= 0.5 and p[t-1] < 0.5]
    for h in hs:
        near = [o for o in onsets if -30 <= o - h <= 60]
        if near: res.append((side, h, min(near, key=lambda o: abs(o - h)) - h))
    print(side, 'heel strikes', len(hs), 'contact onsets', len(onsets))
lags = np.array([r[2] for r in res]) * 1000 / fps
print('matched', len(lags), 'lag ms mean %.0f median %.0f' % (lags.mean(), np.median(lags)) if len(lags) else '')
print(' '.join('%s@%.2fs:%+.0f' % (r[0][0], r[1] / fps, r[2] * 1000 / fps) for r in res))
