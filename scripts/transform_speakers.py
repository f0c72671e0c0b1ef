#!/usr/bin/env python3
"""New test speakers from the corpus voices, for the audio-only vowel/closure check on speakers
the analysis was not tuned on (needs parselmouth).

Praat's "Change gender" (PSOLA) moves a corpus speaker's formants by a ratio and its pitch to a
new median, keeping durations, so the corpus's exact phone timings still hold. The sentences and
the five calibration vowels of the source speaker are transformed alike.

usage: scripts/transform_speakers.py OUT [NAME:SOURCE:FORMANT_RATIO:PITCH_HZ ...]
then:  KUCHIPAKU_SHARED=OUT cargo run --release -p kuchipaku-analysis --example eval_corpus -- NAME ...
Default speakers: the ones in the README's table.
"""
import glob, os, shutil, sys
import parselmouth
from parselmouth.praat import call

CORPUS = os.environ.get('KUCHIPAKU_SHARED', '../shared') + '/corpus'
DEFAULT = ['spk4:spk0:0.85:200', 'spk5:spk1:1.08:300', 'spk6:spk3:0.80:140', 'spk7:spk0:1.0:250',
           'spk8:spk0:1.15:420', 'spkc:spk0:0.80:120', 'spkd:spk0:0.72:110']


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    out = os.path.join(sys.argv[1], 'corpus')
    for sub in ('wav', 'truth', 'calib'):
        os.makedirs(os.path.join(out, sub), exist_ok=True)
    for spec in sys.argv[2:] or DEFAULT:
        name, src, ratio, pitch = spec.split(':')
        audio = glob.glob(f'{CORPUS}/wav/{src}_s*.wav') + glob.glob(f'{CORPUS}/calib/{src}_vowel_?.wav')
        for f in audio:
            moved = call(parselmouth.Sound(f), 'Change gender', 75, 600, float(ratio), float(pitch), 1.0, 1.0)
            sub = 'calib' if '/calib/' in f else 'wav'
            moved.save(os.path.join(out, sub, os.path.basename(f).replace(src, name)), 'WAV')
        for f in glob.glob(f'{CORPUS}/truth/{src}_s*.lab') + glob.glob(f'{CORPUS}/calib/{src}_vowel_?.lab'):
            sub = 'calib' if '/calib/' in f else 'truth'
            shutil.copy(f, os.path.join(out, sub, os.path.basename(f).replace(src, name)))
        print(name, 'from', src, 'formants x', ratio, 'pitch', pitch, 'Hz:', len(audio), 'files')


if __name__ == '__main__':
    main()
