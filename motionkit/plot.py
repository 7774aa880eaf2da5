"""``motionkit plot``: position, velocity and acceleration per joint, with the limits shaded.

matplotlib is the optional ``plot`` extra; it is imported only here, only when plotting.
"""

from __future__ import annotations

import math
import os
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.errors import InputError, PlotUnavailable
from motionkit.files import output_target, replace
from motionkit.limits import check_limits
from motionkit.profiles import AnyMotion, Motion

MAX_DEFAULT_JOINTS = 6
_ROWS = (
    ("position", "deg", 0),
    ("velocity", "deg/s", 1),
    ("acceleration", "deg/s²", 2),
)


# The image formats a plot is written in, by suffix (any case), and how each file begins.
FORMATS = {".png": ("png", b"\x89PNG\r\n\x1a\n"), ".svg": ("svg", b"<?xml"), ".pdf": ("pdf", b"%PDF-")}


def _tight(fig: Any) -> None:
    """The figure laid out tightly where it fits; at a size too small for that, as it is (and
    matplotlib's warning that it could not is not a user's business)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        fig.tight_layout()


def check_output(out: Path) -> Path:
    """Where a plot of ``out`` goes (see :func:`motionkit.files.output_target`); InputError for a
    suffix that is not an image format or a place that cannot be written."""
    if out.suffix.lower() not in FORMATS:
        raise InputError(f"{out}: a plot is written as .png, .svg or .pdf, not {out.suffix or 'a file without suffix'}")
    return output_target(out)


def _save(plt: Any, fig: Any, out: Path, dpi: int) -> None:
    """The figure to ``out``, whole or not at all, checked to begin as its format does."""
    check_output(out)
    kind, magic = FORMATS[out.suffix.lower()]
    try:
        with replace(out) as temporary:
            fig.savefig(temporary, format=kind, dpi=dpi)
            with temporary.open("rb") as written:
                if written.read(len(magic)) != magic:
                    raise InputError(f"{out}: matplotlib wrote something that is not a {kind.upper()} file")
    finally:
        plt.close(fig)


def pyplot() -> Any:
    """matplotlib's pyplot on the Agg backend (files, no window); PlotUnavailable without matplotlib."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise PlotUnavailable(
            "plotting needs matplotlib, the 'plot' extra: pip install 'motionkit[plot]' (or pip install matplotlib)"
        ) from None
    return plt


def window_pyplot() -> Any:
    """matplotlib's pyplot on a backend that opens windows (the platform's own, else Tk);
    PlotUnavailable without matplotlib, without a display, or without a window toolkit."""
    plt = pyplot()
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise PlotUnavailable(
            "--show opens a window, and there is no display here (DISPLAY is not set); "
            "write the preview to a file instead: -o preview.gif"
        )
    backend = {"darwin": "macosx"}.get(sys.platform, "TkAgg")
    try:
        plt.switch_backend(backend)
    except (ImportError, RuntimeError) as err:
        raise PlotUnavailable(
            f"--show found no window toolkit for matplotlib ({backend}: {err}); write the preview to a file with -o"
        ) from None
    return plt


def plot_motion(
    motion: AnyMotion, out: Path, joints: Sequence[str] | None = None, size_px: tuple[int, int] = (1600, 1000)
) -> list[str]:
    """Draw the motion to ``out`` (PNG, SVG or PDF by suffix); returns the joints drawn."""
    plt = pyplot()
    chosen = list(joints) if joints else list(motion.joints[:MAX_DEFAULT_JOINTS])
    curve = motion.curve()
    limits = motion.limits
    report = check_limits(curve, limits)
    t = np.linspace(curve.start_s, curve.end_s, max(2000, 40 * curve.segments))
    values = np.degrees(curve.evaluate(t, (0, 1, 2)))
    dpi = 100
    fig, axes = plt.subplots(
        3, len(chosen), figsize=(size_px[0] / dpi, size_px[1] / dpi), dpi=dpi, sharex=True, squeeze=False
    )
    bounds = {
        0: (np.degrees(limits.min_rad), np.degrees(limits.max_rad)),
        1: (-np.degrees(limits.max_velocity_rad_s), np.degrees(limits.max_velocity_rad_s)),
        2: (-np.degrees(limits.max_acceleration_rad_s2), np.degrees(limits.max_acceleration_rad_s2)),
    }
    stages = [(label, np.degrees(stage(t))) for label, stage in layer_stages(motion)]
    for col, name in enumerate(chosen):
        j = motion.joints.index(name)
        for row, (quantity, unit, d) in enumerate(_ROWS):
            ax = axes[row][col]
            series = values[d][:, j]
            if d == 0:  # a layered motion: the base and each layer's step on the way to the sum
                for k, (label, stage) in enumerate(stages):
                    style = {"color": "0.55", "linestyle": "--"} if k == 0 else {"color": f"C{k + 1}", "alpha": 0.7}
                    ax.plot(t, stage[:, j], linewidth=0.9, label=label, **style)
            ax.plot(t, series, color="tab:blue", linewidth=1.2, label="the sum" if stages else None)
            if d == 0 and stages and col == 0:
                ax.legend(fontsize=7, loc="best")
            _shade_limits(ax, float(bounds[d][0][j]), float(bounds[d][1][j]), series)
            if d == 0 and isinstance(motion, Motion):
                _mark_keyframes(ax, motion, j)
            for v in report.violations:
                if v.joint == name and v.quantity == quantity:
                    shown = float(np.degrees(v.value)) if math.isfinite(v.value) else float(series.max())
                    ax.plot([v.t_s], [shown], "o", color="red", markersize=7, zorder=5)
            if col == 0:
                ax.set_ylabel(f"{quantity} [{unit}]")
            if row == 0:
                ax.set_title(name, fontsize=10)
            if row == 2:
                ax.set_xlabel("t [s]")
            ax.grid(alpha=0.3)
    verdict = "within limits" if report.ok else f"{len(report.violations)} limit violation(s), in red"
    fig.suptitle(f"{motion.name} ({motion.path.name}): {verdict}", fontsize=12)
    _tight(fig)
    _save(plt, fig, out, dpi)
    return chosen


def layer_stages(motion: AnyMotion) -> list[tuple[str, PiecewisePolynomial]]:
    """For a layered motion, the curves to draw beneath the sum: the base, then the base with
    each layer added in turn but the last (whose stage is the sum); for any other motion, and a
    retimed composition (whose stages run on another clock), none."""
    from motionkit.compose import stages
    from motionkit.profiles import LayeredMotion

    if not isinstance(motion, LayeredMotion) or motion.timing is not None:
        return []
    base = motion.base.named()
    steps = stages(base, motion.layers)[:-1]  # the last step is the sum, drawn as the motion
    named = zip(motion.layers[:-1], steps, strict=True)
    return [("the base", base.curve), *((f"+ {layer.name}", step.curve) for layer, step in named)]


def _shade_limits(ax, low: float, high: float, series: FloatArray) -> None:  # type: ignore[no-untyped-def]
    """Grey beyond the limits, a dashed line at each."""
    span = max(high - low, float(np.ptp(series)), 1e-9)
    top = max(high, float(series.max())) + 0.15 * span
    bottom = min(low, float(series.min())) - 0.15 * span
    ax.axhspan(high, top, color="0.85", zorder=0)
    ax.axhspan(bottom, low, color="0.85", zorder=0)
    ax.axhline(high, color="0.5", linestyle="--", linewidth=0.8)
    ax.axhline(low, color="0.5", linestyle="--", linewidth=0.8)
    ax.set_ylim(bottom, top)


def _mark_keyframes(ax, motion: Motion, joint: int) -> None:  # type: ignore[no-untyped-def]
    times, poses = motion.reached_s, np.degrees(motion.poses_rad[:, joint])
    if motion.loop and motion.period_s is not None:
        times, poses = np.r_[times, times[0] + motion.curve().duration_s], np.r_[poses, poses[0]]
    ax.plot(times, poses, "o", color="tab:orange", markersize=4, zorder=4)


def plot_telemetry(csv_text: str, joints: Sequence[str], out: Path, size_px: tuple[int, int] = (1600, 900)) -> None:
    """Commanded against measured position, and the tracking error, from a player's log."""
    plt = pyplot()
    rows = [line.split(",") for line in csv_text.splitlines() if line and not line.startswith("#")]
    header, data = rows[0], np.array(rows[1:], dtype=np.float64)
    t = data[:, header.index("scheduled_s")]
    chosen = list(joints[:MAX_DEFAULT_JOINTS])
    fig, axes = plt.subplots(2, len(chosen), figsize=(size_px[0] / 100, size_px[1] / 100), dpi=100, squeeze=False)
    for col, name in enumerate(chosen):
        cmd, meas = data[:, header.index(f"{name}_cmd_deg")], data[:, header.index(f"{name}_meas_deg")]
        axes[0][col].plot(t, cmd, label="commanded")
        axes[0][col].plot(t, meas, label="simulated", linestyle="--")
        axes[0][col].set_title(name, fontsize=10)
        axes[1][col].plot(t, meas - cmd, color="tab:red")
        axes[1][col].set_xlabel("t [s]")
        for row in (0, 1):
            axes[row][col].grid(alpha=0.3)
    axes[0][0].set_ylabel("position [deg]")
    axes[1][0].set_ylabel("tracking error [deg]")
    axes[0][0].legend(fontsize=8)
    _tight(fig)
    _save(plt, fig, out, 100)


def plot_retiming(before: AnyMotion, after: AnyMotion, out: Path, size_px: tuple[int, int] = (1600, 900)) -> list[str]:
    """``motionkit retime --plot``: per joint, velocity and acceleration against their limits,
    before the retiming (grey) and after it (blue), each on its own time axis from 0."""
    plt = pyplot()
    chosen = list(after.joints[:MAX_DEFAULT_JOINTS])
    limits = after.limits
    fig, axes = plt.subplots(2, len(chosen), figsize=(size_px[0] / 100, size_px[1] / 100), dpi=100, squeeze=False)
    caps = (np.degrees(limits.max_velocity_rad_s), np.degrees(limits.max_acceleration_rad_s2))
    for motion, colour, label in ((before, "tab:gray", "before"), (after, "tab:blue", "after")):
        curve = motion.curve()
        t = np.linspace(curve.start_s, curve.end_s, max(2000, 40 * curve.segments))
        values = np.degrees(curve.evaluate(t, (1, 2)))
        for col, name in enumerate(chosen):
            j = motion.joints.index(name)
            for row in (0, 1):
                axes[row][col].plot(t - t[0], values[row][:, j], color=colour, linewidth=1.1, label=label)
    for col, name in enumerate(chosen):
        j = after.joints.index(name)
        for row, (quantity, unit) in enumerate((("velocity", "deg/s"), ("acceleration", "deg/s²"))):
            ax = axes[row][col]
            for sign in (-1, 1):
                ax.axhline(sign * float(caps[row][j]), color="tab:red", linestyle="--", linewidth=0.9)
            if col == 0:
                ax.set_ylabel(f"{quantity} [{unit}]")
            if row == 0:
                ax.set_title(name, fontsize=10)
            else:
                ax.set_xlabel("t [s]")
            ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(f"{after.name}: {before.duration_s:.3g} s -> {after.duration_s:.3g} s, limits dashed", fontsize=12)
    _tight(fig)
    _save(plt, fig, out, 100)
    return chosen
