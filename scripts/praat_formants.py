#!/usr/bin/env python3
"""Praat (parselmouth) Burg formant check on a synthvowels-style folder.
usage: scripts/praat_formants.py FOLDER [--ceiling 5500|readme] [-v]
Protocol: time_step 0.01, 5 formants, ceiling 5500 (or README: 5000 if f0<170 else 5500),
window 0.025, pre-emphasis 50; per clip the median over frames in [steady_t0, steady_t1]
(NaN ignored); error = |median - truth|; median over clips, overall and by f0 band."""
import parselmouth, csv, numpy as np, sys, os
args = [a for a in sys.argv[1:] if not a.startswith('-')]
D = args[0] if args else '../shared/synthvowels/'
readme = '--ceiling=readme' in sys.argv or 'readme' in args
rows = list(csv.DictReader(open(os.path.join(D, 'truth.csv'))))
res = []
for r in rows:
    s = parselmouth.Sound(os.path.join(D, r['file']))
    f0 = float(r['f0'])
    ceil = (5000 if f0 < 170 else 5500) if readme else 5500
    f = s.to_formant_burg(time_step=0.01, max_number_of_formants=5, maximum_formant=ceil,
                          window_length=0.025, pre_emphasis_from=50)
    t0, t1 = float(r['steady_t0']), float(r['steady_t1'])
    ts = [f.get_time_from_frame_number(i) for i in range(1, f.get_number_of_frames() + 1)]
    ts = [x for x in ts if t0 <= x <= t1]
    est = []
    for k in range(3):
        v = [f.get_value_at_time(k + 1, x) for x in ts]
        v = [x for x in v if x == x]
        est.append(np.median(v) if v else 0.0)
    tr = [float(r['F%d' % (k + 1)]) for k in range(3)]
    res.append((r['file'], f0, est, tr))
f0s = np.array([x[1] for x in res])
E = np.array([[abs(x[2][k] - x[3][k]) for k in range(3)] for x in res])
P = np.array([[abs(x[2][k] - x[3][k]) / x[3][k] for k in range(3)] for x in res])
print('folder', D, 'ceiling', 'readme' if readme else 5500)
for name, m in [('all', f0s > 0), ('f0<170', f0s < 170), ('170-300', (f0s >= 170) & (f0s < 300)),
                ('f0>=300', f0s >= 300)]:
    if m.sum() == 0:
        continue
    print('%-8s n=%3d  ' % (name, m.sum()) + '  '.join(
        'F%d %6.1f Hz (%4.1f%%, %3.0f%% <10%%)' % (k + 1, np.median(E[m, k]), 100 * np.median(P[m, k]),
                                              100 * np.mean(P[m, k] < 0.1)) for k in range(3)))
if '-v' in sys.argv:
    for o in res:
        print(o[0], o[1], '%.0f/%.0f %.0f/%.0f %.0f/%.0f' % (o[2][0], o[3][0], o[2][1], o[3][1], o[2][2], o[3][2]))
