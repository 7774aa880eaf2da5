"""Commands that draw: plot and preview."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from motionkit.cli.app import (
    MotionArg,
    Number,
    app,
    bad_input,
    bad_input_exits,
    load,
    outputs,
)

if TYPE_CHECKING:
    pass


@app.command()
def plot(
    motion: MotionArg,
    output: Annotated[Path, typer.Option("-o", "--output", help="Image file (.png, .svg or .pdf).")] = Path(
        "motion.png"
    ),
    joints: Annotated[list[str] | None, typer.Option("--joints", help="Joints to draw (repeat the option).")] = None,
    size: Annotated[str, typer.Option(help="Image size in pixels, WIDTHxHEIGHT (100 to 10000 each).")] = "1600x1000",
) -> None:
    """Position, velocity and acceleration per joint against time, limits shaded, keyframes marked,
    violations in red."""
    from motionkit.plot import check_output, plot_motion

    try:
        width, height = (int(v) for v in size.lower().split("x"))
        if not (100 <= width <= 10_000 and 100 <= height <= 10_000):
            raise ValueError
    except ValueError:
        bad_input(f"--size must be WIDTHxHEIGHT in pixels, 100 to 10000 each; got {size[:40]!r}")
    with bad_input_exits():
        check_output(output)
    loaded = load(motion)
    outputs(output)  # none of them a file it read
    for name in joints or []:
        if name not in loaded.joints:
            bad_input(f"--joints: {name!r} is not a joint of {motion} ({', '.join(loaded.joints)})")
    with bad_input_exits():
        drawn = plot_motion(loaded, output, joints, (width, height))
    more = len(loaded.joints) - len(drawn)
    hint = f" ({more} more; choose with --joints)" if more > 0 else ""
    typer.echo(f"wrote {output}: {len(drawn)} joints{hint}", err=True)


@app.command()
def preview(
    motion: MotionArg,
    output: Annotated[
        Path,
        typer.Option(
            "-o", "--output", help="FILE.gif or FILE.mp4 (every frame; .mp4 needs the video extra), FILE.png (six)."
        ),
    ] = Path("preview.gif"),
    show: Annotated[
        bool, typer.Option("--show", help="Play it in a window, in real time, until the window is closed.")
    ] = False,
    view: Annotated[str, typer.Option(help="front, side, top or iso.")] = "iso",
    fps: Annotated[float, typer.Option(parser=Number(1, 120, "frames/s"), help="Frames a second.")] = 30.0,
    loops: Annotated[int, typer.Option(min=1, max=100, help="Periods of a looping motion.")] = 1,
    anchor: Annotated[
        str | None,
        typer.Option(help="A URDF link to hold still (a humanoid's foot, say); default the URDF's root."),
    ] = None,
) -> None:
    """The robot as a stick figure moving through the motion, from its robot.toml's URDF: links
    between joint frames, joints as dots (red while at or beyond a limit), the tips' last second
    traced."""
    import time

    from motionkit.preview import render
    from motionkit.preview import show as play_in_window

    loaded = load(motion)
    if show:
        with bad_input_exits():
            frames = play_in_window(loaded, view, fps, loops, anchor=anchor)
        typer.echo(f"window closed after {frames} frames", err=True)
        return
    started = time.perf_counter()
    with bad_input_exits():
        drawn = render(loaded, output, view, fps, loops, anchor=anchor)
    typer.echo(
        f"wrote {output}: {drawn.times_s.size} frames at {fps:g} fps, {view} view, "
        f"in {time.perf_counter() - started:.1f} s",
        err=True,
    )
