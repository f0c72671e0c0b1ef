#!/usr/bin/env python3
"""Held-out synthetic Japanese vowels, following shared/synthvowels/README.md.

Klatt-style cascade formant synthesiser at 48 kHz -> linear-phase FIR lowpass,
decimate by 3 -> 16 kHz, 16-bit mono WAV.  numpy only.

usage: scripts/synth_vowels.py --seed 7 --out /tmp/set7

A held-out set for `cargo run --release -p kuchipaku-analysis --example eval_synth -- --dir /tmp/set7`:
the same recipe as shared/synthvowels (seed 1) with another seed. Measured with Praat To Formant
(burg) the sets made so far come out like the original (F1/F2 median errors 18/22 Hz for seed 7).
"""
import argparse, csv, os, wave
import numpy as np

FS_HI = 48000
FS = 16000
DEC = FS_HI // FS

TABLE = {
    'male': {'a': [750, 1200, 2550, 3400, 4200], 'i': [290, 2250, 3000, 3500, 4300],
             'u': [340, 1350, 2350, 3350, 4200], 'e': [470, 1950, 2600, 3450, 4250],
             'o': [480, 830, 2450, 3350, 4150]},
    'female': {'a': [920, 1480, 2850, 4000, 4800], 'i': [350, 2750, 3300, 4100, 4900],
               'u': [390, 1650, 2750, 3950, 4800], 'e': [560, 2350, 3000, 4000, 4850],
               'o': [550, 950, 2800, 3900, 4750]},
}
VOWELS = ['a', 'i', 'u', 'e', 'o']
# bandwidth ranges (Hz), matched to the ranges in shared/synthvowels/truth.csv
BW_RANGE = [(50, 110), (62, 140), (100, 200), (150, 300), (200, 400)]
COLS = ['file', 'vowel', 'f0', 'F1', 'F2', 'F3', 'F4', 'F5', 'B1', 'B2', 'B3', 'B4', 'B5',
        'speaker', 'table', 'scale', 'dur', 'steady_t0', 'steady_t1', 'F6', 'B6', 'F7', 'B7']


def lowpass_fir(ntaps=241, cutoff=7300.0, fs=FS_HI, beta=8.6):
    """Linear-phase (symmetric, odd length) Kaiser-windowed sinc, unity DC gain."""
    n = np.arange(ntaps) - (ntaps - 1) / 2
    h = 2 * cutoff / fs * np.sinc(2 * cutoff / fs * n) * np.kaiser(ntaps, beta)
    return h / h.sum()


H_LP = lowpass_fir()


def decimate(x):
    """Polyphase-equivalent: FIR lowpass (delay compensated) then keep every DEC-th sample."""
    d = (len(H_LP) - 1) // 2
    y = np.convolve(x, H_LP)[d:d + len(x)]
    return y[::DEC]


def resonate(x, F, B, fs=FS_HI):
    """Klatt second-order resonator (unity DC gain); F, B scalar or per-sample arrays."""
    N = len(x)
    F = np.broadcast_to(np.asarray(F, float), (N,))
    B = np.broadcast_to(np.asarray(B, float), (N,))
    T = 1.0 / fs
    r = np.exp(-np.pi * B * T)
    c = -r * r
    b = 2 * r * np.cos(2 * np.pi * F * T)
    a = 1 - b - c
    a = a.tolist(); b = b.tolist(); c = c.tolist(); xs = x.tolist()
    y = [0.0] * N
    y1 = y2 = 0.0
    for n in range(N):
        v = a[n] * xs[n] + b[n] * y1 + c[n] * y2
        y[n] = v
        y2 = y1
        y1 = v
    return np.array(y)


def smoothstep(u):
    u = np.clip(u, 0, 1)
    return 0.5 - 0.5 * np.cos(np.pi * u)


def source(rng, t, f0c, spk, t_on, t_off, fade_in, fade_out):
    """Rosenberg pulse train (flow derivative) plus aspiration noise, at FS_HI."""
    oq, ratio, jit, shim, asp_db = spk['oq'], spk['ratio'], spk['jitter'], spk['shimmer'], spk['asp_db']
    # pulse onset times with jitter
    onsets, periods, amps = [], [], []
    tk = t_on
    while tk < t_off:
        f = np.interp(tk, t, f0c)
        T = (1.0 / f) * (1 + jit * rng.standard_normal())
        onsets.append(tk); periods.append(T); amps.append(1 + shim * rng.standard_normal())
        tk += T
    onsets = np.array(onsets); periods = np.array(periods); amps = np.array(amps)
    # flow at sample times (one extra sample for the derivative)
    tt = np.concatenate([t, [t[-1] + 1.0 / FS_HI]])
    k = np.searchsorted(onsets, tt, side='right') - 1
    valid = k >= 0
    kk = np.clip(k, 0, None)
    ph = tt - onsets[kk]
    Tk = periods[kk]
    Te = oq * Tk                      # open phase length
    Tp = Te * ratio / (1 + ratio)     # opening
    Tn = Te / (1 + ratio)             # closing
    g = np.zeros_like(tt)
    m1 = valid & (ph < Tp)
    g[m1] = 0.5 * (1 - np.cos(np.pi * ph[m1] / Tp[m1]))
    m2 = valid & (ph >= Tp) & (ph < Te)
    g[m2] = np.cos(np.pi * (ph[m2] - Tp[m2]) / (2 * Tn[m2]))
    valid &= tt < t_off
    g *= amps[kk] * valid
    openph = (m1 | m2) & valid
    exc = np.diff(g) * FS_HI          # flow derivative (lip radiation folded in)
    openph = openph[:-1]
    voiced = (t >= t_on) & (t < t_off)
    vrms = np.sqrt(np.mean(exc[voiced] ** 2))
    # aspiration: white noise, louder in the open phase
    gate = np.where(openph, 1.0, 0.3)
    nz = rng.standard_normal(len(t)) * gate
    nz *= vrms * 10 ** (asp_db / 20) / np.sqrt(np.mean(nz[voiced] ** 2))
    s = (exc + nz) * voiced
    # voicing fades
    env = smoothstep((t - t_on) / fade_in) * smoothstep((t_off - t) / fade_out)
    return s * env


def targets(rng, table, vowel, scale):
    F = np.array(TABLE[table][vowel], float) * scale * (1 + 0.03 * rng.standard_normal(5))
    for i in range(1, 5):            # keep >= 200 Hz apart
        if F[i] < F[i - 1] + 200:
            F[i] = F[i - 1] + 200
    return F


def make_clip(rng, spk, vowel, f0_clip, fixed=None):
    """fixed: optional dict (a truth.csv row) to re-synthesise given F/B/F6/F7/dur/steady part."""
    dur = rng.uniform(0.40, 0.60) if fixed is None else float(fixed['dur'])
    N = int(round(dur * FS_HI))
    N -= N % DEC
    dur = N / FS_HI
    t = np.arange(N) / FS_HI
    lead = 0.02
    t_on, t_off = lead, dur - lead
    glide = rng.uniform(0.05, 0.09)
    t0 = t_on + glide + 0.01          # formants are already constant from t_on + glide
    tail = rng.uniform(0.06, 0.10)    # end-drift section before the trailing noise
    t1 = t_off - tail
    if fixed is not None:
        t0, t1 = float(fixed['steady_t0']), float(fixed['steady_t1'])
        glide = t0 - 0.01 - t_on
    fade_in = rng.uniform(0.025, 0.040)
    fade_out = rng.uniform(0.030, 0.050)

    # formant targets and trajectories
    F = targets(rng, spk['table'], vowel, spk['scale'])
    B = np.array([rng.uniform(lo, hi) for lo, hi in BW_RANGE])
    F6 = F[4] + 1000 * spk['scale'] * rng.uniform(0.9, 1.1)
    B6 = rng.uniform(400, 700)
    F7 = F6 + 1100 * spk['scale'] * rng.uniform(0.9, 1.1)
    B7 = rng.uniform(500, 900)
    if fixed is not None:
        F = np.array([float(fixed['F%d' % k]) for k in range(1, 6)])
        B = np.array([float(fixed['B%d' % k]) for k in range(1, 6)])
        F6, B6, F7, B7 = (float(fixed[k]) for k in ('F6', 'B6', 'F7', 'B7'))
    onset_fac = np.array([rng.uniform(0.65, 0.90), 1 + rng.uniform(-0.15, 0.15),
                          1 + rng.uniform(-0.15, 0.15), 1.0, 1.0])
    end_fac = 1 + rng.uniform(-0.08, 0.08, 5)
    up = smoothstep((t - t_on) / glide)
    dn = smoothstep((t - t1) / (dur - t1))
    traj = [F[i] * (onset_fac[i] + (1 - onset_fac[i]) * up) * (1 + (end_fac[i] - 1) * dn)
            for i in range(5)]
    # keep trajectories >= 200 Hz apart everywhere (steady part is unaffected)
    for i in range(1, 5):
        traj[i] = np.maximum(traj[i], traj[i - 1] + 200)

    # f0 contour: declination + wobble, scaled so the steady-part mean equals f0_clip
    decl = rng.uniform(0.03, 0.10)
    wob_f = rng.uniform(3, 6)
    shape = (1 - decl * t / dur) * (1 + 0.004 * np.sin(2 * np.pi * wob_f * t + rng.uniform(0, 2 * np.pi)))
    st = (t >= t0) & (t <= t1)
    f0c = shape * f0_clip / shape[st].mean()
    f0_true = f0c[st].mean()

    x = source(rng, t, f0c, spk, t_on, t_off, fade_in, fade_out)
    for i in range(5):
        x = resonate(x, traj[i], B[i])
    x = resonate(x, F6, B6)
    x = resonate(x, F7, B7)
    y = decimate(x)
    y *= 10 ** (rng.uniform(-8, -3) / 20) / np.abs(y).max()
    y += rng.standard_normal(len(y)) * 10 ** (-75 / 20)   # -75 dBFS floor, never digital zero
    q = np.clip(np.round(y * 32768), -32768, 32767).astype(np.int16)
    row = dict(vowel=vowel, f0='%.1f' % f0_true,
               **{'F%d' % (i + 1): '%.1f' % F[i] for i in range(5)},
               **{'B%d' % (i + 1): '%.1f' % B[i] for i in range(5)},
               table=spk['table'], scale='%.3f' % spk['scale'], dur='%.4f' % (len(q) / FS),
               steady_t0='%.4f' % t0, steady_t1='%.4f' % t1,
               F6='%.1f' % F6, B6='%.1f' % B6, F7='%.1f' % F7, B7='%.1f' % B7)
    return q, row


def write_wav(path, q):
    with wave.open(path, 'wb') as w:
        w.setnchannels(1); w.setsampwidth(2); w.setframerate(FS)
        w.writeframes(q.tobytes())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--seed', type=int, default=7)
    ap.add_argument('--out', required=True)
    ap.add_argument('--speakers', type=int, default=20)
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)
    os.makedirs(a.out, exist_ok=True)
    nm = (a.speakers + 1) // 2; nf = a.speakers // 2
    rows = []
    for s in range(a.speakers):
        male = s % 2 == 0
        j = s // 2
        lo, hi, n = (90, 180, nm) if male else (170, 380, nf)
        f0_spk = lo + (j + rng.uniform()) * (hi - lo) / n          # stratified over the range
        spk = dict(table='male' if male else 'female', scale=rng.uniform(0.85, 1.2),
                   oq=rng.uniform(0.5, 0.7), ratio=rng.uniform(2, 3.5),
                   jitter=rng.uniform(0.005, 0.012), shimmer=rng.uniform(0.02, 0.05),
                   asp_db=rng.uniform(-34, -24))
        for v in VOWELS:
            f0_clip = np.clip(f0_spk * (1 + 0.02 * rng.standard_normal()), lo - 2, hi)
            q, row = make_clip(rng, spk, v, f0_clip)
            fn = 'd%02d_%s.wav' % (s, v)
            write_wav(os.path.join(a.out, fn), q)
            row.update(file=fn, speaker='d%02d' % s)
            rows.append(row)
    with open(os.path.join(a.out, 'truth.csv'), 'w', newline='') as f:
        w = csv.DictWriter(f, fieldnames=COLS)
        w.writeheader()
        for r in rows:
            w.writerow(r)


if __name__ == '__main__':
    main()
