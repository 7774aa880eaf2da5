"""``motionkit preview``: the robot as a stick figure, moving as the motion moves it.

Links are segments between joint frames, joints are dots, and the tips (links with no child:
feet, hands, a head) trace the last second of their path. Every frame's joint positions come
from one vectorised forward-kinematics call over the whole sampled motion
(:mod:`motionkit.kinematics`). A joint at or beyond one of its limits (position, velocity or
acceleration) at a frame's time is drawn red in that frame. matplotlib is the optional ``plot``
extra; a GIF is written with the Pillow that matplotlib brings.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from motionkit.curve import FloatArray
from motionkit.errors import InputError
from motionkit.files import output_target, replace
from motionkit.kinematics import Description, forward_kinematics, load_urdf
from motionkit.plot import pyplot
from motionkit.profiles import AnyMotion

# Screen x and y of each view, as rows over world x, y, z, in REP 103's axes (x forward, y left,
# z up). A URDF drawn in other axes (the Bioloid GP's has x to its side) shows its front in "side".
VIEWS = {
    "front": np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]),
    "side": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
    "top": np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0]]),
    "iso": np.array([[math.sqrt(0.5), -math.sqrt(0.5), 0.0], [-0.40824829, -0.40824829, 0.81649658]]),
}
FORMATS = (".gif", ".png")
TRACE_S = 1.0
LIMIT_COLOUR, JOINT_COLOUR, TIP_COLOUR = "#d62728", "#1f77b4", "#2ca02c"


@dataclass
class Preview:
    """What was drawn: frame times, and where each tip was on screen in each frame (pixels
    from the top left corner), for whoever wants to look again."""

    times_s: FloatArray
    tips: tuple[str, ...]
    tip_pixels: list[FloatArray] = field(default_factory=list)  # one (tips, 2) array a frame


def description_of(motion: AnyMotion) -> Description:
    """The motion's robot's URDF, parsed; InputError when its robot.toml names none."""
    urdf = motion.robot.urdf
    if urdf is None:
        raise InputError(
            f'{motion.robot.path}: the robot has no urdf = "..." in [robot], so there is nothing to draw '
            "(motionkit import urdf writes a robot.toml that has one)"
        )
    description = load_urdf(urdf)
    missing = [name for name in motion.joints if name not in {j.name for j in description.joints}]
    if missing:
        raise InputError(f"{urdf}: the URDF has no joint {missing[0]!r}, which the motion moves")
    return description


def _at_limits(motion: AnyMotion, times: FloatArray) -> NDArray[np.bool_]:
    """Per frame and joint: whether the joint is at or beyond a limit then, (frames, joints) bools."""
    curve, limits = motion.curve(), motion.limits
    p, v, a = curve.evaluate(times, (0, 1, 2))
    tolerance = 1e-3  # within a thousandth of a limit is at it (a retimed motion runs 1e-6 inside)
    result: NDArray[np.bool_] = (
        (p <= limits.min_rad + tolerance)
        | (p >= limits.max_rad - tolerance)
        | (np.abs(v) >= limits.max_velocity_rad_s * (1 - tolerance))
        | (np.abs(a) >= limits.max_acceleration_rad_s2 * (1 - tolerance))
    )
    return result


def render(
    motion: AnyMotion,
    out: Path,
    view: str = "iso",
    fps: float = 30.0,
    loops: int = 1,
    size_px: tuple[int, int] = (640, 640),
) -> Preview:
    """Draw ``motion`` to ``out`` (.gif: every frame; .png: one frame every sixth of the motion,
    side by side) at ``fps`` frames a second, from ``view``."""
    if out.suffix.lower() not in FORMATS:
        raise InputError(f"{out}: a preview is written as .gif or .png, not {out.suffix or 'a file without suffix'}")
    if view not in VIEWS:
        raise InputError(f"--view must be one of {', '.join(VIEWS)}, not {view!r}")
    output_target(out)
    description = description_of(motion)
    plt = pyplot()
    curve = motion.curve()
    span = curve.duration_s * (loops if curve.periodic else 1)
    frames = max(round(span * fps), 1)
    times = curve.start_s + np.arange(frames) / fps
    angles = curve(times)
    positions = forward_kinematics(description, {name: angles[:, j] for j, name in enumerate(motion.joints)})
    axes_of = VIEWS[view]
    screen = {link: xyz @ axes_of.T for link, xyz in positions.items()}  # (frames, 2)
    at_limit = _at_limits(motion, times)
    joint_index = {name: j for j, name in enumerate(motion.joints)}
    bones = [(j.parent, j.child, joint_index.get(j.name)) for j in description.joints]
    parents = {j.parent for j in description.joints}
    tips = tuple(link for link in description.links if link not in parents and link != description.root)
    everything = np.concatenate([s for s in screen.values()])
    low, high = everything.min(axis=0), everything.max(axis=0)
    middle, half = (low + high) / 2, max(float((high - low).max()) / 2, 1e-3) * 1.15
    fig = plt.figure(figsize=(size_px[0] / 100, size_px[1] / 100), dpi=100)
    ax = fig.add_axes((0.02, 0.02, 0.96, 0.9))
    ax.set_xlim(middle[0] - half, middle[0] + half)
    ax.set_ylim(middle[1] - half, middle[1] + half)
    ax.set_aspect("equal")
    ax.set_axis_off()
    preview = Preview(times, tips)
    trace_frames = max(round(TRACE_S * fps), 1)

    # the artists, made once and moved each frame
    bone_lines = [ax.plot([], [], color="#555555", linewidth=2.0, zorder=1)[0] for _ in bones]
    dots = {
        red: ax.plot(
            [], [], "o", linestyle="none", color=LIMIT_COLOUR if red else JOINT_COLOUR, markersize=5, zorder=3
        )[0]
        for red in (False, True)
    }
    traces = [ax.plot([], [], color=TIP_COLOUR, linewidth=1.0, alpha=0.7, zorder=2)[0] for _ in tips]
    tip_dots = ax.plot([], [], "o", linestyle="none", color=TIP_COLOUR, markersize=6, zorder=4)[0]
    title = fig.suptitle("", fontsize=11)
    height = fig.canvas.get_width_height()[1]

    def draw(k: int) -> None:
        places: dict[bool, list[FloatArray]] = {False: [screen[description.root][k]], True: []}
        for line, (parent, child, j) in zip(bone_lines, bones, strict=True):
            a, b = screen[parent][k], screen[child][k]
            line.set_data([a[0], b[0]], [a[1], b[1]])
            places[j is not None and bool(at_limit[k, j])].append(b)  # the joint sits at its child's frame
        for red, artist in dots.items():
            points = np.array(places[red]).reshape(-1, 2)
            artist.set_data(points[:, 0], points[:, 1])
        for line, tip in zip(traces, tips, strict=True):
            path = screen[tip][max(0, k - trace_frames) : k + 1]
            line.set_data(path[:, 0], path[:, 1])
        now = np.array([screen[t][k] for t in tips]).reshape(-1, 2)
        tip_dots.set_data(now[:, 0], now[:, 1])
        loop = int((times[k] - curve.start_s) // curve.duration_s) + 1 if curve.periodic else 1
        title.set_text(
            f"{motion.name}   t = {times[k] - curve.start_s:6.2f} s" + (f"   loop {loop}" if curve.periodic else "")
        )
        fig.canvas.draw()
        pixels = ax.transData.transform(now) if tips else np.zeros((0, 2))
        pixels[:, 1] = height - pixels[:, 1]
        preview.tip_pixels.append(pixels)

    try:
        if out.suffix.lower() == ".gif":
            images: list[Any] = []
            for k in range(frames):
                draw(k)
                images.append(_image(fig, images[0] if images else None))
            with replace(out) as temporary:
                images[0].save(
                    temporary,
                    format="GIF",
                    save_all=True,
                    append_images=images[1:],
                    duration=round(1000 / fps),
                    loop=0,
                    disposal=2,
                )
        else:
            picks = np.linspace(0, frames - 1, 6).round().astype(int)
            strip = []
            for k in picks:
                draw(int(k))
                strip.append(np.asarray(_image(fig).convert("RGB")))
            from PIL import Image

            with replace(out) as temporary:
                Image.fromarray(np.concatenate(strip, axis=1)).save(temporary, format="PNG")
            preview.times_s = times[picks]
    finally:
        plt.close(fig)
    return preview


def _image(fig: Any, palette: Any = None) -> Any:
    """The figure as a Pillow image of few colours: ``palette``'s (each pixel mapped to the
    nearest of them, several times faster than finding colours a frame), or without one its own
    64 chosen with every colour a preview uses in the mix, red among them, so that a limit's red
    in a later frame keeps its colour."""
    from PIL import Image

    rgb = Image.fromarray(np.asarray(fig.canvas.buffer_rgba())).convert("RGB")
    if palette is not None:
        return rgb.quantize(palette=palette, dither=Image.Dither.NONE)
    inks = [LIMIT_COLOUR, JOINT_COLOUR, TIP_COLOUR, "#555555", "#000000"]
    shades = [
        tuple(round(w * int(ink[i : i + 2], 16) + (1 - w) * 255) for i in (1, 3, 5))
        for ink in inks
        for w in (1.0, 0.75, 0.5, 0.25)
    ]
    swatch = Image.new("RGB", (rgb.width, 8 * len(shades)), "white")
    for k, shade in enumerate(shades):
        swatch.paste(shade, (0, 8 * k, rgb.width, 8 * k + 8))
    both = Image.new("RGB", (rgb.width, rgb.height + swatch.height))
    both.paste(rgb, (0, 0))
    both.paste(swatch, (0, rgb.height))
    chosen = both.quantize(colors=64, dither=Image.Dither.NONE)
    return rgb.quantize(palette=chosen, dither=Image.Dither.NONE)
