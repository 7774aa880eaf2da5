"""A sound started with a motion: a WAV file played from the moment a live robot's play begins.

``robot.play(motion, audio="cue.wav")`` (see :meth:`motionkit.live.LiveRobot.play`) gives the play
a start time (``start_at``, or half a second from now), and a :class:`Cue` that starts the sound
then, on a thread of the script's (the loop's process is never held up by it). The sound goes
to a :class:`Sink`: by default the sound card, through ``sounddevice`` (the ``audio`` extra:
``pip install -e ".[audio]"``); any object with ``start(sound)`` and ``stop()`` will do (a mixer
of your own, or the test suite's recorder). A play that ends other than completed (cancelled,
replaced, a fault) stops its sound when the script next hears of it.

The sound starts when the motion does, give or take the thread's wake-up (about a millisecond)
and the sound device's own output latency, which a sink may declare (``latency_s``): the cue
starts that much earlier.
"""

from __future__ import annotations

import threading
import time
import wave
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from motionkit.errors import InputError

_LONGEST_S = 3600.0  # a sound of an hour at most (bounded memory)


@dataclass(frozen=True)
class Sound:
    """Samples (frames, channels), floats in -1..1, at ``rate_hz`` frames a second."""

    samples: NDArray[np.float32]
    rate_hz: int

    @property
    def duration_s(self) -> float:
        return float(self.samples.shape[0]) / self.rate_hz


def load_wav(path: str | Path) -> Sound:
    """A PCM WAV file (8, 16, 24 or 32 bits, any channels) as a :class:`Sound`; InputError
    saying what is wrong with a file that is not one."""
    where = Path(path)
    try:
        with wave.open(str(where), "rb") as wav:
            width, channels, rate, frames = wav.getsampwidth(), wav.getnchannels(), wav.getframerate(), wav.getnframes()
            if not 1 <= channels <= 64 or not 1000 <= rate <= 384_000:
                raise InputError(f"{where}: {channels} channels at {rate} Hz is not a sound this plays")
            if frames / rate > _LONGEST_S:
                raise InputError(f"{where}: {frames / rate:.0f} s long; a cue is at most {_LONGEST_S:g} s")
            data = wav.readframes(frames)
    except (wave.Error, EOFError) as err:
        raise InputError(f"{where}: not a PCM WAV file ({err})") from None
    except OSError as err:
        raise InputError(f"{where}: {err.strerror or err}") from None
    if width == 1:
        raw = (np.frombuffer(data, dtype=np.uint8).astype(np.float32) - 128.0) / 128.0
    elif width == 2:
        raw = np.frombuffer(data, dtype="<i2").astype(np.float32) / 32768.0
    elif width == 3:
        bytes3 = np.frombuffer(data, dtype=np.uint8).reshape(-1, 3).astype(np.int32)
        value = bytes3[:, 0] | (bytes3[:, 1] << 8) | (bytes3[:, 2] << 16)
        raw = (np.where(value >= 1 << 23, value - (1 << 24), value)).astype(np.float32) / float(1 << 23)
    elif width == 4:
        raw = np.frombuffer(data, dtype="<i4").astype(np.float32) / float(1 << 31)
    else:
        raise InputError(f"{where}: {8 * width}-bit samples; a cue is 8, 16, 24 or 32-bit PCM")
    usable = raw.size - raw.size % channels
    return Sound(raw[:usable].reshape(-1, channels), rate)


class Sink(Protocol):
    """Where a cue's sound goes: ``start`` it (returning at once), ``stop`` it."""

    def start(self, sound: Sound) -> None: ...

    def stop(self) -> None: ...


class DeviceSink:
    """The default sound device, through ``sounddevice`` (the ``audio`` extra)."""

    def __init__(self) -> None:
        try:
            import sounddevice  # type: ignore[import-not-found, unused-ignore]
        except (ImportError, OSError) as err:  # OSError: the PortAudio library is missing
            raise InputError(
                f'a sound needs the audio extra (pip install -e ".[audio]") and a sound device: {err}'
            ) from None
        self._device = sounddevice
        try:
            latency = sounddevice.query_devices(kind="output")["default_low_output_latency"]
        except Exception as err:  # no device: said here, before anything moves
            raise InputError(f"no sound device to play on: {err}") from None
        self.latency_s = float(latency)

    def start(self, sound: Sound) -> None:
        self._device.play(sound.samples, sound.rate_hz, blocking=False)

    def stop(self) -> None:
        self._device.stop()


class Cue:
    """A sound to start at a time (``time.monotonic()``), on a thread of its own: ``start_at``
    arms it, ``stop`` silences it (or disarms it); ``started_s`` is when it started (None
    before)."""

    def __init__(self, sound: str | Path | Sound, sink: Sink | None = None) -> None:
        self.sound = sound if isinstance(sound, Sound) else load_wav(sound)
        self.sink: Sink = sink if sink is not None else DeviceSink()
        self.started_s: float | None = None
        self._stopped = threading.Event()
        self._thread: threading.Thread | None = None

    def start_at(self, monotonic_s: float) -> None:
        ahead = float(getattr(self.sink, "latency_s", 0.0))

        def run() -> None:
            while not self._stopped.is_set():
                left = monotonic_s - ahead - time.monotonic()
                if left <= 0:
                    break
                self._stopped.wait(min(left, 0.5) if left > 0.002 else 0.0)
            if not self._stopped.is_set():
                self.started_s = time.monotonic() + ahead
                self.sink.start(self.sound)

        self._thread = threading.Thread(target=run, name="motionkit cue", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stopped.set()
        if self.started_s is not None:
            self.sink.stop()


__all__ = ["Cue", "DeviceSink", "Sink", "Sound", "load_wav"]
