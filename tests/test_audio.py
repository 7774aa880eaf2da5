"""A sound started with a motion: WAV files through the real loader, the cue's timing judged by
what it handed its sink (a recorder: the tests have no sound card)."""

from __future__ import annotations

import math
import sys
import time
import wave
from pathlib import Path

import numpy as np
import pytest

import motionkit as mk
from motionkit.audio import Cue, DeviceSink, Sound, load_wav
from motionkit.live import connect
from tests.paths import PAN_TILT, ROOT

SCAN = ROOT / "profiles" / "pan-tilt" / "scan.toml"


def write_wav(path: Path, seconds: float, rate: int = 8000, channels: int = 2, width: int = 2) -> Path:
    t = np.arange(int(seconds * rate)) / rate
    tone = 0.5 * np.sin(2 * math.pi * 440.0 * t)
    frames = np.repeat(tone[:, None], channels, axis=1)
    scale = {1: 127, 2: 32767, 4: 2**31 - 1}[width]
    data = (frames * scale).astype({1: np.int16, 2: "<i2", 4: "<i4"}[width])
    if width == 1:
        data = (data + 128).astype(np.uint8)
    with wave.open(str(path), "wb") as out:
        out.setnchannels(channels)
        out.setsampwidth(width)
        out.setframerate(rate)
        out.writeframes(data.tobytes())
    return path


class Recorder:
    """A sink that keeps what it was asked to do, and when."""

    latency_s = 0.0

    def __init__(self) -> None:
        self.started: list[tuple[float, Sound]] = []
        self.stopped = 0

    def start(self, sound: Sound) -> None:
        self.started.append((time.monotonic(), sound))

    def stop(self) -> None:
        self.stopped += 1


@pytest.mark.parametrize("width", [1, 2, 4])
def test_a_wav_file_loads_as_samples_in_range(tmp_path: Path, width: int) -> None:
    sound = load_wav(write_wav(tmp_path / "tone.wav", 0.5, width=width))
    assert sound.rate_hz == 8000 and sound.samples.shape == (4000, 2) and sound.duration_s == 0.5
    assert 0.45 < float(np.abs(sound.samples).max()) <= 0.51


def test_what_is_not_a_sound_is_an_input_error_and_no_device_says_what_to_install(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    bad = tmp_path / "cue.wav"
    bad.write_bytes(b"RIFF....not a wave")
    with pytest.raises(mk.InputError, match="not a PCM WAV file"):
        load_wav(bad)
    with pytest.raises(mk.InputError, match="No such file"):
        load_wav(tmp_path / "missing.wav")
    monkeypatch.setitem(sys.modules, "sounddevice", None)  # as where the extra is not installed
    with pytest.raises(mk.InputError, match=r"a sound needs the audio extra \(pip install -e \"\.\[audio\]\"\)"):
        DeviceSink()


@pytest.mark.realtime
def test_a_sound_starts_with_the_motion_and_stops_when_it_is_cancelled(tmp_path: Path) -> None:
    sink = Recorder()
    cue = Cue(write_wav(tmp_path / "cue.wav", 2.0), sink)
    with connect(mk.load_robot(PAN_TILT)) as head:
        begin = time.time() + 1.0
        scan = head.play(SCAN, loops=None, start_at=begin, audio=cue)
        assert scan.cue is cue
        while head.progress()[0] < 0.3:
            time.sleep(0.01)
        into = head.progress()[0]
        assert len(sink.started) == 1 and cue.started_s is not None
        assert into >= 0.3 and sink.stopped == 0
        wall_started = cue.started_s + (time.time() - time.monotonic())
        assert begin - 0.002 <= wall_started < begin + 0.5  # never before the motion's start, and with it
        scan.cancel()
        assert scan.wait(5.0).outcome == "cancelled"
        assert sink.stopped == 1  # the motion stopped short: so did its sound
