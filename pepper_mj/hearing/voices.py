"""What callers say under acoustic hearing: speech that was spoken, with its pauses and onsets.

The utterances come from Debian packages (``scripts/system-packages.sh`` installs them): LibriVox
readings and spoken card numbers from ``pocketsphinx-testdata`` (public domain), the spoken channel
names of ``alsa-utils`` (``/usr/share/sounds/alsa``, its ``Noise.wav`` left out), and what a caller
calls said by ``espeak-ng`` and ``flite`` in several voices, rates and pitches. Each utterance is
brought to the localiser's rate and to one active speech level, A-weighted (the RMS over its 20 ms
frames within 30 dB of its loudest: ITU-T P.56's active level, simplified), and the utterances are
strung into one stream with the pauses between them, drawn once. A caller begins to speak at the
start of an utterance drawn per caller and goes on along the stream, so callers say different
things, their buffers falling on speech and on its pauses as they come.
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
import wave
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

RECORDED = ("/usr/share/pocketsphinx/test/data/librivox", "/usr/share/pocketsphinx/test/data/cards",
            "/usr/share/sounds/alsa")
"""Folders of recorded speech (every WAV in them, but alsa-utils' Noise.wav)."""
NOT_SPEECH = {"Noise.wav"}
CALLS = ("Excuse me!", "Hello! Over here, please.", "Hey, robot!", "Pepper, can you help me?")
ESPEAK_VOICES = (("en-us+f3", 160, 60), ("en-gb+m3", 140, 40), ("en-us+f5", 185, 75),
                 ("en-gb-scotland+m1", 150, 50), ("en-us+m7", 130, 30), ("en-gb-x-rp+f2", 170, 65))
"""espeak-ng voice, words a minute, pitch (0-99)."""
FLITE_VOICES = ("slt", "awb", "rms", "kal16")
PAUSE_S = (0.3, 1.2)
"""The pause between one utterance and the next."""
FRAME_S = 0.02
ACTIVE_RANGE_DB = 30.0


class VoiceError(ValueError):
    """A WAV file that cannot be spoken (the message names it), or no speech at all."""


def a_weighting(f_hz: np.ndarray) -> np.ndarray:
    """IEC 61672-1's A-weighting as an amplitude gain, 1 at 1 kHz."""
    f2 = np.asarray(f_hz, dtype=float) ** 2
    ra = 12194.0**2 * f2**2 / ((f2 + 20.6**2) * np.sqrt((f2 + 107.7**2) * (f2 + 737.9**2)) * (f2 + 12194.0**2))
    return ra * 10.0 ** (2.0 / 20.0)


def active_rms(x: np.ndarray, fs: float) -> float:
    """The A-weighted RMS of ``x`` over its active frames (within 30 dB of the loudest 20 ms)."""
    weighted = np.fft.irfft(np.fft.rfft(x) * a_weighting(np.fft.rfftfreq(len(x), 1.0 / fs)), len(x))
    n = max(1, int(FRAME_S * fs))
    frames = weighted[: len(weighted) // n * n].reshape(-1, n) if len(weighted) >= n else weighted[None, :]
    power = np.mean(frames**2, axis=1)
    active = power[power >= power.max() * 10.0 ** (-ACTIVE_RANGE_DB / 10.0)]
    return float(np.sqrt(np.mean(active)))


def _onset(x: np.ndarray, fs: float) -> int:
    """The first sample of the first 20 ms frame within 30 dB of the loudest."""
    n = max(1, int(FRAME_S * fs))
    power = np.mean(x[: len(x) // n * n].reshape(-1, n) ** 2, axis=1) if len(x) >= n else np.mean(x**2)[None]
    return int(np.argmax(power >= power.max() * 10.0 ** (-ACTIVE_RANGE_DB / 10.0))) * n


def read_wav(path: Path, fs: float) -> np.ndarray:
    """A WAV file's first channel as floats at ``fs``; refused in one line naming the file."""
    try:
        with wave.open(str(path)) as w:
            width, rate, channels = w.getsampwidth(), w.getframerate(), w.getnchannels()
            raw = w.readframes(w.getnframes())
    except (OSError, EOFError, wave.Error) as err:
        raise VoiceError(f"{path}: not a WAV file that can be read ({err})") from None
    if width not in (1, 2, 4):
        raise VoiceError(f"{path}: {8 * width}-bit samples; use 8-, 16- or 32-bit PCM")
    kind = {1: np.uint8, 2: np.int16, 4: np.int32}[width]
    x = np.frombuffer(raw, dtype=kind).astype(float)
    x = (x - 128.0) / 128.0 if width == 1 else x / float(np.iinfo(kind).max)
    x = x[: len(x) // channels * channels].reshape(-1, channels)[:, 0]
    if rate != int(fs):
        from scipy.signal import resample_poly  # a second to load: only where a file needs it

        g = np.gcd(int(rate), int(fs))
        x = resample_poly(x, int(fs) // g, int(rate) // g)
    if not x.size or not np.any(x):
        raise VoiceError(f"{path}: holds no sound")
    return x


@dataclass(frozen=True)
class Utterance:
    name: str
    """Where it came from: ``librivox/...``, ``alsa/Front_Center``, ``espeak-ng/en-us+f3 160 60``."""
    samples: np.ndarray
    """At the localiser's rate, unit active level."""


def recorded(fs: float, folders: tuple[str, ...] = RECORDED) -> list[Utterance]:
    out = []
    for folder in map(Path, folders):
        for wav in sorted(folder.glob("*.wav")) if folder.is_dir() else ():
            if wav.name not in NOT_SPEECH:
                x = read_wav(wav, fs)
                out.append(Utterance(f"{folder.name}/{wav.stem}", x / active_rms(x, fs)))
    return out


def synthesised(fs: float) -> list[Utterance]:
    """The calls said by espeak-ng's and flite's voices (each voice one call, in turn); none where
    the program is missing."""
    jobs = []  # (name, the command that says a call into a WAV file)
    if shutil.which("espeak-ng"):
        jobs += [(f"espeak-ng/{v} {rate} {pitch}",
                  lambda wav, call, v=v, rate=rate, pitch=pitch: ["espeak-ng", "-v", v, "-s", str(rate), "-p",
                                                                  str(pitch), "-w", wav, call])
                 for v, rate, pitch in ESPEAK_VOICES]
    if shutil.which("flite"):
        jobs += [(f"flite/{v}", lambda wav, call, v=v: ["flite", "-voice", v, "-o", wav, "-t", call])
                 for v in FLITE_VOICES]
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for i, (name, command) in enumerate(jobs):
            wav = Path(tmp) / f"{i}.wav"
            done = subprocess.run(command(str(wav), CALLS[i % len(CALLS)]), capture_output=True, timeout=30)
            if done.returncode == 0 and wav.exists():
                x = read_wav(wav, fs)
                out.append(Utterance(name, x / active_rms(x, fs)))
    return out


class SpeechStream:
    """Utterances one after another with pauses between them (drawn once, from seed 0), looped."""

    def __init__(self, utterances: list[Utterance], fs: float) -> None:
        if not utterances:
            raise VoiceError("no speech to call with: install pocketsphinx-testdata, alsa-utils, espeak-ng or "
                             "flite (scripts/system-packages.sh), or use hearing with speech-shaped noise")
        rng = np.random.default_rng(0)
        order = rng.permutation(len(utterances))
        pieces, onsets, at = [], [], 0
        for i in order:
            x = utterances[i].samples
            onsets.append(at + _onset(x, fs))
            pieces += [x, np.zeros(int(rng.uniform(*PAUSE_S) * fs))]
            at += len(x) + len(pieces[-1])
        self.samples = np.concatenate(pieces)
        self.onsets = np.array(onsets)
        """Where each utterance begins: its first active frame (a caller calls from one of them)."""
        self.sources = tuple(u.name for u in utterances)
        self.fs = fs

    def segment(self, start: int, size: int) -> np.ndarray:
        """``size`` samples from ``start`` (any integer: the stream loops)."""
        at = (start + np.arange(size)) % len(self.samples)
        return self.samples[at]


@cache
def bundled_stream(fs: float) -> SpeechStream:
    """The recorded and synthetic speech of this machine's Debian packages, once per process."""
    return SpeechStream(recorded(fs) + synthesised(fs), fs)
