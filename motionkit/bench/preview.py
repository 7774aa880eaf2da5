"""``motionkit bench preview``: how long a preview takes to render, beside matplotlib's own way
of saving the same animation, measured in the same run.

The workload is one shipped motion (the hexapod's walk by default: 10.2 s, 18 joints) at 30
frames a second, 640 x 640 pixels. The reference draws the very same figure (the same
:class:`motionkit.preview.Stage`, its artists moved each frame) through matplotlib's
``FuncAnimation.save`` with its ``PillowWriter``, which chooses a palette for every frame; ours
keeps one palette for the whole GIF. The MP4 row runs only with the ``video`` extra. Each row
also says how the render time compares with the motion's own duration (below 1: faster than the
robot would play it).
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from motionkit.bench.report import table
from motionkit.preview import Stage, description_of, render
from motionkit.profiles import AnyMotion

REAL_TIME_TARGET = 1.0  # a GIF of the motion renders in at most the motion's own duration


@dataclass(frozen=True)
class PreviewRow:
    """One way of rendering the workload, and how long it took."""

    name: str
    frames: int
    seconds: float
    size_bytes: int


def _timed(name: str, out: Path, draw: Callable[[], int]) -> PreviewRow:
    started = time.perf_counter()
    frames = draw()
    return PreviewRow(name, frames, time.perf_counter() - started, out.stat().st_size)


def preview_rows(motion: AnyMotion, fps: float = 30.0, mp4: bool = True) -> list[PreviewRow]:
    """Ours (GIF, then MP4 when imageio-ffmpeg is there) and matplotlib's FuncAnimation with
    PillowWriter (the reference) on ``motion``, each written to a temporary folder."""
    from motionkit.plot import pyplot

    plt = pyplot()
    from matplotlib.animation import FuncAnimation, PillowWriter

    rows = []
    with tempfile.TemporaryDirectory(prefix="motionkit-bench-preview-") as folder:
        gif, ref, video = Path(folder) / "ours.gif", Path(folder) / "reference.gif", Path(folder) / "ours.mp4"
        rows.append(_timed("motionkit preview, GIF", gif, lambda: render(motion, gif, "iso", fps).times_s.size))

        def reference() -> int:
            stage = Stage(plt, motion, description_of(motion), "iso", fps, 1, (640, 640))
            animation = FuncAnimation(stage.fig, stage.draw, frames=stage.times.size, cache_frame_data=False)
            animation.save(ref, writer=PillowWriter(fps=round(fps)))
            plt.close(stage.fig)
            return int(stage.times.size)

        rows.append(_timed("matplotlib FuncAnimation + PillowWriter, GIF (reference)", ref, reference))
        if mp4:
            try:
                import imageio_ffmpeg  # noqa: F401
            except ImportError:
                pass
            else:
                rows.append(
                    _timed("motionkit preview, MP4", video, lambda: render(motion, video, "iso", fps).times_s.size)
                )
    return rows


def render_preview(rows: list[PreviewRow], motion: AnyMotion) -> str:
    """What was rendered, and each renderer's time against the reference's and the motion's own."""
    reference = next(r for r in rows if "reference" in r.name)
    duration = motion.curve().duration_s
    cells = [
        (
            r.name,
            f"{r.seconds:.2f}",
            f"{r.seconds / reference.seconds:.2f}",
            f"{r.seconds / duration:.2f}",
            f"{r.size_bytes / 1e3:.0f}",
        )
        for r in rows
    ]
    title = f"{motion.name}: {duration:.2f} s, {len(motion.joints)} joints, {reference.frames} frames"
    return title + "\n" + table(("renderer", "seconds", "x ref", "x real time", "kB"), cells)


def preview_met(rows: list[PreviewRow], motion: AnyMotion) -> bool:
    """Whether our GIF rendered within the motion's own duration."""
    return rows[0].seconds <= REAL_TIME_TARGET * motion.curve().duration_s
