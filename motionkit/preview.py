"""``motionkit preview``: the robot as a stick figure, moving as the motion moves it.

Links are segments between joint frames, joints are dots, and the tips (links with no child:
feet, hands, a head) trace the last second of their path. A tip is drawn on from its frame to
the far end of its geometry (the URDF's visual, else its collision shapes: boxes, cylinders,
spheres, STL meshes where their files are found), so a forearm or a foot past the last joint
shows; the legend names the tips with no geometry to reach. Every frame's joint positions come
from one vectorised forward-kinematics call over the whole sampled motion
(:mod:`motionkit.kinematics`). A joint is drawn red in every frame during which it is at or
beyond one of its limits (position, velocity or acceleration), found exactly over the frame's
whole time, not only at its instant: a limit broken for a moment between two frame times still
shows. matplotlib is the optional ``plot`` extra; a GIF is written with the Pillow that
matplotlib brings, an MP4 with the ffmpeg of the ``video`` extra (imageio-ffmpeg), and
``--show`` plays the motion in a window, in real time, until the window is closed.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from motionkit.curve import FloatArray, PiecewisePolynomial
from motionkit.errors import InputError, PlotUnavailable
from motionkit.files import output_target, replace
from motionkit.kinematics import Description, link_frames, link_points, load_urdf
from motionkit.limits import check_limits, segment_range
from motionkit.plot import pyplot, window_pyplot
from motionkit.profiles import AnyMotion

# Screen x (to the right) and y (up) of each view, as rows over world x, y, z in REP 103's axes
# (x forward, y left, z up). Their cross product points at the viewer: in front (+x), at the
# robot's right side (-y), above (+z), and, for iso, in front, to the right and above. A URDF
# drawn in other axes (the Bioloid GP's has x to its side) shows its front in "side".
VIEWS = {
    "front": np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
    "side": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
    "top": np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0]]),
    "iso": np.array([[math.sqrt(0.5), math.sqrt(0.5), 0.0], [-1 / math.sqrt(6), 1 / math.sqrt(6), math.sqrt(2 / 3)]]),
}
FORMATS = (".gif", ".mp4", ".png")
TRACE_S = 1.0
MAX_GIF_FRAMES = 900  # 30 s at 30 fps: about 370 MB of 640 x 640 frames before the GIF is written
LIMIT_COLOUR, JOINT_COLOUR, TIP_COLOUR, TARGET_COLOUR = "#d62728", "#1f77b4", "#2ca02c", "#9467bd"


@dataclass
class Preview:
    """What was drawn: frame times, and where each tip was on screen in each frame (pixels
    from the top left corner), for whoever wants to look again."""

    times_s: FloatArray
    tips: tuple[str, ...]
    tip_pixels: list[FloatArray] = field(default_factory=list)  # one (tips, 2) array a frame
    at_limit: NDArray[np.bool_] = field(default_factory=lambda: np.zeros((0, 0), bool))  # (frames, joints)
    # the places the motion's Cartesian keyframes ask (link, keyframe time, where drawn, pixels)
    targets: list[tuple[str, float, FloatArray]] = field(default_factory=list)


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


def cartesian_targets(motion: AnyMotion) -> list[tuple[str, float, FloatArray]]:
    """The places a keyframe motion's Cartesian keyframes ask (link, when the keyframe is
    reached, the point in the URDF's root frame); none for other motions."""
    from motionkit.profiles import Motion

    if not isinstance(motion, Motion):
        return []
    tables = motion.document.get("keyframe", [])
    return [
        (str(table["link"]), float(t), np.asarray(table["xyz_m"], dtype=np.float64))
        for table, t in zip(tables, motion.reached_s, strict=True)
        if "link" in table and "xyz_m" in table
    ]


def _expect_view(view: str) -> None:
    if view not in VIEWS:
        raise InputError(f"--view must be one of {', '.join(VIEWS)}, not {view!r}")


def frame_times(motion: AnyMotion, fps: float, loops: int = 1) -> FloatArray:
    """The times of a preview's frames: ``fps`` a second over the motion (``loops`` periods of a
    loop), at least one."""
    curve = motion.curve()
    span = curve.duration_s * (loops if curve.periodic else 1)
    return curve.start_s + np.arange(max(round(span * fps), 1)) / fps


def at_limits(motion: AnyMotion, fps: float, loops: int = 1) -> NDArray[np.bool_]:
    """Per frame and joint (frames, joints): whether the joint is at or beyond a limit at any
    moment of the frame's time, from half a frame before its instant to half a frame after.

    The curve gets a breakpoint at every boundary between two frames, and the exact check's own
    extremes (:func:`motionkit.limits.check_limits`, :func:`motionkit.limits.segment_range`) are
    taken piece by piece, so a limit broken between two frame instants is in the frame whose time
    holds it, and a step (an unbounded derivative) is in the frame of its knot. Within a
    thousandth of a limit counts as at it (a retimed motion runs a millionth inside).
    """
    curve, limits = motion.curve(), motion.limits
    times = frame_times(motion, fps, loops)
    if curve.periodic and loops > 1:  # the loops shown, as one curve that repeats after all of them
        laps = curve.unrolled(loops)
        curve = PiecewisePolynomial(laps.breakpoints_s, laps.coeffs, periodic=True)
    edges = times[:-1] + 0.5 / fps
    pieces = curve.refined(edges)
    frame_of = np.searchsorted(edges, pieces.breakpoints_s[:-1], side="right")  # each piece's frame
    first = np.searchsorted(frame_of, np.arange(times.size))  # every frame holds a piece
    peaks = check_limits(pieces, limits).segment_peaks  # (3, pieces, joints): |v|, |a|, |j|
    low, _, high, _ = segment_range(pieces)
    tolerance = 1e-3
    result: NDArray[np.bool_] = (
        (np.minimum.reduceat(low, first) <= limits.min_rad + tolerance)
        | (np.maximum.reduceat(high, first) >= limits.max_rad - tolerance)
        | (np.maximum.reduceat(peaks[0], first) >= limits.max_velocity_rad_s * (1 - tolerance))
        | (np.maximum.reduceat(peaks[1], first) >= limits.max_acceleration_rad_s2 * (1 - tolerance))
    )
    return result


class Stage:
    """A preview's figure: its artists, made once, and the screen position of every link frame
    in every frame of the motion; :meth:`draw` moves the artists to frame ``k``."""

    def __init__(
        self,
        plt: Any,
        motion: AnyMotion,
        description: Description,
        view: str,
        fps: float,
        loops: int,
        size_px: tuple[int, int],
        anchor: str | None = None,
    ) -> None:
        self.motion, self.curve, self.root = motion, motion.curve(), description.root
        self.times = frame_times(motion, fps, loops)
        angles = self.curve(self.times)
        frames = link_frames(description, {name: angles[:, j] for j, name in enumerate(motion.joints)})
        if anchor is not None:  # every frame moved so that the anchor stays where it is in the first
            if anchor not in frames:
                raise InputError(
                    f"--anchor: the URDF has no link {anchor!r}; its links: {', '.join(description.links)}"
                )
            held = frames[anchor]
            frames = {link: held[0] @ np.linalg.inv(held) @ frame for link, frame in frames.items()}
        self.screen = {link: frame[:, :3, 3] @ VIEWS[view].T for link, frame in frames.items()}  # (frames, 2)
        self.at_limit = at_limits(motion, fps, loops)
        joint_index = {name: j for j, name in enumerate(motion.joints)}
        self.bones = [(j.parent, j.child, joint_index.get(j.name)) for j in description.joints]
        parents = {j.parent for j in description.joints}
        self.tips = tuple(link for link in description.links if link not in parents and link != description.root)
        self.trace_frames = max(round(TRACE_S * fps), 1)
        # a tip link (a foot, a forearm) reaches past its own frame: drawn to the point of its
        # geometry furthest from the frame, which its trace then follows
        self.ends: dict[str, FloatArray] = {}
        self.unseen: list[str] = []
        urdf = motion.robot.urdf
        for tip in self.tips:
            points, why = link_points(description, urdf, tip) if urdf is not None else (None, "no URDF")
            if points is None:
                self.unseen.append(f"{tip} ({why})")
                continue
            far = np.append(points[int(np.argmax(np.linalg.norm(points, axis=1)))], 1.0)
            self.ends[tip] = (frames[tip] @ far)[:, :3] @ VIEWS[view].T

        self.targets = cartesian_targets(motion)  # (link, time, point in the root frame)
        self.target_screen = np.array([point for _, _, point in self.targets]).reshape(-1, 3) @ VIEWS[view].T
        if anchor is not None and self.targets:  # each drawn as the anchoring moves its keyframe's frame
            at = [int(np.argmin(np.abs(self.times - t))) for _, t, _ in self.targets]
            moved = [
                (held[0] @ np.linalg.inv(held[k]) @ np.append(point, 1.0))[:3]
                for k, (_, _, point) in zip(at, self.targets, strict=True)
            ]
            self.target_screen = np.array(moved).reshape(-1, 3) @ VIEWS[view].T
        everything = np.concatenate([*self.screen.values(), *self.ends.values(), self.target_screen])
        low, high = everything.min(axis=0), everything.max(axis=0)
        middle, half = (low + high) / 2, max(float((high - low).max()) / 2, 1e-3) * 1.15
        self.fig = fig = plt.figure(figsize=(size_px[0] / 100, size_px[1] / 100), dpi=100)
        self.ax = ax = fig.add_axes((0.02, 0.02, 0.96, 0.9))
        ax.set_xlim(middle[0] - half, middle[0] + half)
        ax.set_ylim(middle[1] - half, middle[1] + half)
        ax.set_aspect("equal")
        ax.set_axis_off()
        self.bone_lines = [ax.plot([], [], color="#555555", linewidth=2.0, zorder=1)[0] for _ in self.bones]
        self.dots = {
            red: ax.plot(
                [], [], "o", linestyle="none", color=LIMIT_COLOUR if red else JOINT_COLOUR, markersize=5, zorder=3
            )[0]
            for red in (False, True)
        }
        self.end_lines = {tip: ax.plot([], [], color="#555555", linewidth=2.0, zorder=1)[0] for tip in self.ends}
        self.traces = [ax.plot([], [], color=TIP_COLOUR, linewidth=1.0, alpha=0.7, zorder=2)[0] for _ in self.tips]
        drawn = f"tips drawn to their geometry's far end: {', '.join(self.ends)}" if self.ends else ""
        missing = f"drawn to their frames (no geometry to reach past them): {', '.join(self.unseen)}"
        legend = "; ".join(text for text in (drawn, missing if self.unseen else "") if text)
        self.legend = fig.text(0.01, 0.005, legend, fontsize=6, color="#555555", wrap=True) if legend else None
        self.tip_dots = ax.plot([], [], "o", linestyle="none", color=TIP_COLOUR, markersize=6, zorder=4)[0]
        if self.targets:  # the places asked, drawn throughout as crosses
            ax.plot(*self.target_screen.T, "x", linestyle="none", color=TARGET_COLOUR, markersize=8, zorder=5)
            fig.text(0.99, 0.005, "x: the places the keyframes ask", fontsize=6, color=TARGET_COLOUR, ha="right")
        self.title = fig.suptitle("", fontsize=11)

    def draw(self, k: int) -> None:
        """The artists at frame ``k`` (the canvas is drawn by whoever shows or saves it)."""
        screen = self.screen
        places: dict[bool, list[FloatArray]] = {False: [screen[self.root][k]], True: []}
        for line, (parent, child, j) in zip(self.bone_lines, self.bones, strict=True):
            a, b = screen[parent][k], screen[child][k]
            line.set_data([a[0], b[0]], [a[1], b[1]])
            places[j is not None and bool(self.at_limit[k, j])].append(b)  # the joint sits at its child's frame
        for red, artist in self.dots.items():
            points = np.array(places[red]).reshape(-1, 2)
            artist.set_data(points[:, 0], points[:, 1])
        for tip, line in self.end_lines.items():
            a, b = screen[tip][k], self.ends[tip][k]
            line.set_data([a[0], b[0]], [a[1], b[1]])
        for line, tip in zip(self.traces, self.tips, strict=True):
            path = self.ends.get(tip, screen[tip])[max(0, k - self.trace_frames) : k + 1]
            line.set_data(path[:, 0], path[:, 1])
        now = self._tips_at(k)
        self.tip_dots.set_data(now[:, 0], now[:, 1])
        curve, elapsed = self.curve, self.times[k] - self.curve.start_s
        loop = f"   loop {int(elapsed // curve.duration_s) + 1}" if curve.periodic else ""
        self.title.set_text(f"{self.motion.name}   t = {elapsed:6.2f} s{loop}")

    def _tips_at(self, k: int) -> FloatArray:
        return np.array([self.ends.get(t, self.screen[t])[k] for t in self.tips]).reshape(-1, 2)

    def tip_pixels(self, k: int) -> FloatArray:
        """Where the tips are drawn in frame ``k``, pixels from the top left corner."""
        pixels: FloatArray = self.ax.transData.transform(self._tips_at(k)) if self.tips else np.zeros((0, 2))
        pixels[:, 1] = self.fig.canvas.get_width_height()[1] - pixels[:, 1]
        return pixels

    def frame(self, k: int, preview: Preview) -> Any:
        """Frame ``k`` drawn on the canvas, its tips noted in ``preview``; the canvas's RGBA buffer."""
        self.draw(k)
        self.fig.canvas.draw()
        preview.tip_pixels.append(self.tip_pixels(k))
        if self.targets and not preview.targets:  # (the axes take their final place at the first draw)
            drawn = self.ax.transData.transform(self.target_screen)
            drawn[:, 1] = self.fig.canvas.get_width_height()[1] - drawn[:, 1]
            preview.targets = [(link, t, pixels) for (link, t, _), pixels in zip(self.targets, drawn, strict=True)]
        return self.fig.canvas.buffer_rgba()


def render(
    motion: AnyMotion,
    out: Path,
    view: str = "iso",
    fps: float = 30.0,
    loops: int = 1,
    size_px: tuple[int, int] = (640, 640),
    anchor: str | None = None,
) -> Preview:
    """Draw ``motion`` to ``out`` at ``fps`` frames a second, from ``view``: .gif and .mp4 hold
    every frame, .png one frame every sixth of the motion, side by side. The URDF's root link
    stays still, or ``anchor``, a link (a humanoid's foot) that then holds its first frame's place."""
    suffix = out.suffix.lower()
    if suffix not in FORMATS:
        raise InputError(
            f"{out}: a preview is written as .gif, .mp4 or .png, not {out.suffix or 'a file without suffix'}"
        )
    _expect_view(view)
    output_target(out)
    frames = frame_times(motion, fps, loops).size
    if suffix == ".gif" and frames > MAX_GIF_FRAMES:  # a GIF's frames are all held until it is written
        raise InputError(
            f"{out}: {frames:,} frames ({frames / fps:g} s at {fps:g} fps) are more than the {MAX_GIF_FRAMES:,} "
            "a GIF is written with (it holds every frame in memory until the end); lower --fps, or write "
            ".mp4 (streamed to the encoder a frame at a time, any length)"
        )
    description = description_of(motion)
    write_frames = _mp4_writer() if suffix == ".mp4" else None  # before any drawing: a missing extra says so first
    plt = pyplot()
    stage = Stage(plt, motion, description, view, fps, loops, size_px, anchor)
    preview = Preview(stage.times, stage.tips, at_limit=stage.at_limit)
    try:
        if suffix == ".gif":
            images: list[Any] = []
            for k in range(stage.times.size):
                images.append(_image(stage.frame(k, preview), images[0] if images else None))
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
        elif write_frames is not None:
            with replace(out) as temporary:
                _write_mp4(write_frames, temporary, stage, preview, fps)
                with temporary.open("rb") as written:
                    if written.read(8)[4:] != b"ftyp":
                        raise InputError(f"{out}: ffmpeg wrote something that is not an MP4 file")
        else:
            from PIL import Image

            picks = np.linspace(0, stage.times.size - 1, 6).round().astype(int)
            strip = [np.asarray(Image.fromarray(np.asarray(stage.frame(int(k), preview)))) for k in picks]
            with replace(out) as temporary:
                Image.fromarray(np.concatenate(strip, axis=1)).convert("RGB").save(temporary, format="PNG")
            preview.times_s, preview.at_limit = stage.times[picks], stage.at_limit[picks]
    finally:
        plt.close(stage.fig)
    return preview


def _mp4_writer() -> Any:
    """imageio-ffmpeg's frame writer; PlotUnavailable without the ``video`` extra."""
    try:
        from imageio_ffmpeg import write_frames
    except ImportError:
        raise PlotUnavailable(
            "an .mp4 preview needs imageio-ffmpeg, the 'video' extra: pip install 'motionkit[video]' (or write a .gif)"
        ) from None
    return write_frames


def _write_mp4(write_frames: Any, path: Path, stage: Stage, preview: Preview, fps: float) -> None:
    """Every frame to ``path`` as H.264 in an MP4 (yuv420p, which every player reads)."""
    width, height = stage.fig.canvas.get_width_height()
    writer = write_frames(
        str(path),
        (width, height),
        fps=fps,
        codec="libx264",
        quality=8,
        macro_block_size=2,  # yuv420p needs even sides; any other size is the figure's own
        output_params=["-f", "mp4"],  # the temporary file's suffix is not .mp4
        ffmpeg_log_level="error",
    )
    try:
        writer.send(None)  # the generator starts ffmpeg
        for k in range(stage.times.size):
            rgba = np.asarray(stage.frame(k, preview))
            writer.send(np.ascontiguousarray(rgba[:, :, :3]).tobytes())
        writer.close()
    except (OSError, RuntimeError) as err:
        raise InputError(f"{path.name}: ffmpeg could not write the video: {err}") from None


def show(
    motion: AnyMotion,
    view: str = "iso",
    fps: float = 30.0,
    loops: int = 1,
    size_px: tuple[int, int] = (640, 640),
    anchor: str | None = None,
) -> int:
    """Play ``motion`` in a window, in real time and over and over, until the window is closed;
    returns how many frames were drawn. Each tick draws the frame of the time that has passed,
    so a slow machine drops frames rather than slowing the motion down."""
    _expect_view(view)
    description = description_of(motion)
    plt = window_pyplot()
    stage = Stage(plt, motion, description, view, fps, loops, size_px, anchor)
    stage.fig.canvas.manager.set_window_title(f"motionkit preview: {motion.name}")
    frames, drawn, started = stage.times.size, 0, time.perf_counter()

    def tick() -> None:
        nonlocal drawn
        stage.draw(int((time.perf_counter() - started) * fps) % frames)
        stage.fig.canvas.draw_idle()
        drawn += 1

    timer = stage.fig.canvas.new_timer(interval=max(1, round(1000 / fps)))
    timer.add_callback(tick)
    stage.draw(0)
    timer.start()
    try:
        plt.show()
    finally:
        timer.stop()
        plt.close(stage.fig)
    return drawn


def _image(rgba: Any, palette: Any = None) -> Any:
    """A canvas's RGBA buffer as a Pillow image of few colours: ``palette``'s (each pixel mapped to the
    nearest of them, several times faster than finding colours a frame), or without one its own
    64 chosen with every colour a preview uses in the mix, red among them, so that a limit's red
    in a later frame keeps its colour."""
    from PIL import Image

    rgb = Image.fromarray(np.asarray(rgba)).convert("RGB")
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
