"""Commands on motion files: methods, demo, check, info, export, retime."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from motionkit.cli.app import (
    RATE,
    SECONDS,
    MotionArg,
    Number,
    app,
    bad_input,
    bad_input_exits,
    finish,
    load,
    outputs,
)

if TYPE_CHECKING:
    from motionkit.profiles import AnyMotion, Motion
    from motionkit.retime import Retiming


@app.command()
def methods() -> None:
    """List the interpolation methods, their options and whether they pass through keyframes."""
    from motionkit.families import INTERPOLATING, METHODS, method_options

    for name in METHODS:
        options = ", ".join(f"{k}{' (required)' if req else ''}" for k, req in method_options(name).items())
        kind = "interpolating" if name in INTERPOLATING else "approximating"
        typer.echo(f"{name:24} {kind:14} options: {options or 'none'}")


@app.command()
def shipped(
    copy: Annotated[
        Path | None, typer.Option(help="Copy them into this folder (as profiles/ is laid out in the checkout).")
    ] = None,
) -> None:
    """List the robots and motions shipped with motionkit, and where they are installed; with
    --copy, copy them into a folder of your own, where every command of the README runs as it is
    written (from that folder's parent, as profiles/ROBOT/MOTION.toml)."""
    from motionkit.files import copy_shipped, shipped_files
    from motionkit.files import shipped as shipped_path

    if copy is None:
        typer.echo(f"shipped with motionkit, in {shipped_path()}:")
        for name in shipped_files():
            typer.echo(f"  {name}")
        return
    with bad_input_exits():
        written = copy_shipped(copy)
    typer.echo(f"copied {len(written)} files into {copy}: try `motionkit check {copy / 'hexapod' / 'tripod.toml'}`")


@app.command()
def demo(
    rate: Annotated[float, typer.Option(parser=RATE, help="Stream rate for the streaming step, Hz.")] = 200.0,
    loops: Annotated[int, typer.Option(min=1, max=1000, help="Gait loops to stream.")] = 3,
) -> None:
    """Tour the engine on a built-in 18-servo hexapod tripod gait: every family's continuity
    and exact limit check, a retime onto the limits, and a setpoint stream."""
    from motionkit.demo import run_demo

    raise typer.Exit(run_demo(rate_hz=rate, loops=loops, echo=typer.echo))


@app.command()
def check(
    motion: MotionArg,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object instead of the report.")] = False,
) -> None:
    """Validate a motion, report continuity per knot and the exact limit check per joint.

    Exit 0: within limits; 1: a limit is broken; 2: the file (or its robot) is malformed.
    """
    from motionkit.profiles.report import check_document, json_ready, render_check

    doc = check_document(load(motion))
    text = json.dumps(json_ready(doc), indent=2, ensure_ascii=False, allow_nan=False) if as_json else None
    typer.echo(text if text is not None else render_check(doc))
    finish(doc["ok"])


@app.command()
def info(
    path: Annotated[Path, typer.Argument(help="A motion file or a robot.toml.", show_default=False)],
) -> None:
    """A summary of a robot (servos, ids, limits) or of a motion (method, duration, joints)."""
    from motionkit.profiles import TOP_KEYS, Section, load_robot, read_toml
    from motionkit.profiles.report import render_motion, render_robot

    with bad_input_exits():
        top = read_toml(path, "file")
        if "joint" in top or "bus" in top:
            typer.echo(render_robot(load_robot(path)))
            return
        # every key of a motion file (a retimed one's [timing] too), and a robot file's
        Section(top, str(path), "the file", (*TOP_KEYS, "robot", "bus", "joint"))
    typer.echo(render_motion(load(path)))


@app.command()
def export(
    motion: MotionArg,
    rate: Annotated[
        float,
        typer.Option(
            "--rate",
            parser=Number(0, 100_000, "Hz", above=True),
            help="Samples per second, Hz.",
            show_default=False,
        ),
    ],
    output: Annotated[
        Path | None, typer.Option("-o", "--output", help="FILE.csv or FILE.npz (default: CSV on stdout).")
    ] = None,
    loops: Annotated[int, typer.Option(min=1, max=10_000, help="Periods of a looping motion to export.")] = 1,
    derivatives: Annotated[bool, typer.Option(help="Add <joint>_deg_s and <joint>_deg_s2 columns.")] = False,
) -> None:
    """Sample a motion at a fixed rate: t_s, then <joint>_deg per joint (degrees)."""
    from motionkit import export as exporter
    from motionkit.files import output_target
    from motionkit.stream import check_loops, sample

    if output is not None and output.suffix.lower() not in (".csv", ".npz"):
        bad_input(f"--output must end in .csv or .npz, got {output.name}")
    with bad_input_exits():
        if output is not None:
            output_target(output)
    loaded = load(motion)
    outputs(output)  # none of them a file it read
    with bad_input_exits():
        check_loops(loaded.loop, loops, "--loops ")
    with bad_input_exits():
        samples = sample(loaded.curve(), rate, loops=loops)
        if output is None:
            typer.echo(exporter.to_csv(samples, loaded.joints, derivatives), nl=False)
            return
        exporter.write(samples, loaded.joints, output, derivatives)
    typer.echo(f"wrote {samples.t_s.size} samples of {len(loaded.joints)} joints to {output}", err=True)


@app.command()
def mirror(
    motion: MotionArg,
    output: Annotated[Path | None, typer.Option("-o", "--output", help="Where to write (default: print).")] = None,
) -> None:
    """Mirror a keyframe motion left for right: each joint takes its counterpart's keys (robot.toml's
    mirror = ...), negated where the pair's mirror_flips says. The file written loads, and its
    curve is the mirrored curve exactly."""
    from motionkit.files import output_target, resolve
    from motionkit.profiles import Motion, load_any, write_motion
    from motionkit.profiles.mirroring import mirrored_motion

    with bad_input_exits():
        target = output_target(output) if output is not None else None
    loaded = load(motion)
    outputs(output)  # not a file it read
    if not isinstance(loaded, Motion):
        bad_input(f"{motion} is not a keyframe motion: mirror its parts, or mirror = true on a sequence's part")
    with bad_input_exits():
        text = mirrored_motion(loaded, target or resolve(loaded.path), loaded.robot.mirroring())
        if target is None:
            load_any(loaded.path, text=text)  # what is printed loads, from where the motion is
            typer.echo(text, nl=False)
            return
        written = write_motion(target, text)
    typer.echo(f"wrote {target}: {written.name}, {len(written.joints)} joints mirrored", err=True)


def _relative_to(path: Path, folder: Path) -> str:
    import os

    from motionkit.files import resolve

    return os.path.relpath(resolve(path), resolve(folder))


def _same_robot(first: AnyMotion, second: AnyMotion) -> None:
    from motionkit.files import resolve

    if resolve(first.robot.path) != resolve(second.robot.path):
        bad_input(f"{second.path} is for robot {second.robot.path}, {first.path} for {first.robot.path}")


@app.command()
def crossfade(
    first: MotionArg,
    second: Annotated[Path, typer.Argument(help="The motion faded into.", show_default=False)],
    overlap: Annotated[
        float, typer.Option("--overlap", parser=SECONDS, help="Seconds the two overlap, eased (minjerk).")
    ] = 0.5,
    output: Annotated[Path, typer.Option("-o", "--output", help="The sequence file to write.")] = Path(
        "crossfade.toml"
    ),
) -> None:
    """Fade one motion into another: a sequence of the two whose second part starts OVERLAP seconds
    before the first ends, the two mixed by a minimum-jerk ease (C2 at both seams)."""
    from motionkit.files import output_target
    from motionkit.profiles import write_motion
    from motionkit.profiles.writer import SequenceText

    with bad_input_exits():
        target = output_target(output)
    a, b = load(first), load(second)
    outputs(output)
    _same_robot(a, b)
    folder = target.parent
    parts: list[tuple[str, int, float | None, bool, float | None]] = [
        (_relative_to(a.path, folder), 1, None, False, None),
        (_relative_to(b.path, folder), 1, None, False, overlap),
    ]
    comments = [f"Written by `motionkit crossfade`: {a.path.name} into {b.path.name} over {overlap:g} s."]
    text = SequenceText(f"{a.name}-to-{b.name}", _relative_to(a.robot.path, folder), parts, comments).render()
    with bad_input_exits():
        written = write_motion(target, text)
    typer.echo(f"wrote {target}: {written.duration_s:.3f} s, {a.name} into {b.name} over {overlap:g} s", err=True)


@app.command()
def layer(
    base: MotionArg,
    layers: Annotated[list[Path], typer.Argument(help="The motions layered on top, in order.", show_default=False)],
    mode: Annotated[
        str, typer.Option("--mode", help="add (offsets from each layer's first pose) or override.")
    ] = "add",
    mask: Annotated[
        str | None, typer.Option("--mask", help="Only these joints of each layer, comma-separated.")
    ] = None,
    weight: Annotated[float, typer.Option("--weight", parser=Number(-10, 10), help="Each layer's weight.")] = 1.0,
    offset: Annotated[
        float, typer.Option("--offset", parser=SECONDS, help="Seconds into the base each layer starts.")
    ] = 0.0,
    fade_in: Annotated[float, typer.Option("--fade-in", parser=SECONDS, help="override: seconds to ease in.")] = 0.0,
    fade_out: Annotated[float, typer.Option("--fade-out", parser=SECONDS, help="override: seconds to ease out.")] = 0.0,
    output: Annotated[Path, typer.Option("-o", "--output", help="The layered file to write.")] = Path("layered.toml"),
) -> None:
    """Layer motions on a base motion, exactly: a layered motion file (docs/formats.md) that check,
    plot, preview and play take as they take any motion."""
    from motionkit.files import output_target

    if mode not in ("add", "override"):
        bad_input(f"--mode is add or override, got {mode!r}")
    if mode == "add" and (fade_in or fade_out):
        bad_input("--fade-in and --fade-out go with --mode override")
    with bad_input_exits():
        target = output_target(output)
    loaded = load(base)
    on_top = [load(p) for p in layers]
    outputs(output)
    for other in on_top:
        _same_robot(loaded, other)
    names = [n.strip() for n in mask.split(",")] if mask else None
    header = f"# Written by `motionkit layer`: {', '.join(p.name for p in layers)} on {loaded.path.name}."
    written = _write_layered(target, loaded, on_top, header, mode, names, weight, offset, fade_in, fade_out)
    typer.echo(f"wrote {target}: {len(on_top)} layer(s) on {loaded.name}, {written.duration_s:.3f} s", err=True)


def _write_layered(
    target: Path,
    loaded: AnyMotion,
    on_top: list[AnyMotion],
    header: str,
    mode: str,
    names: list[str] | None,
    weight: float,
    offset: float,
    fade_in: float,
    fade_out: float,
) -> AnyMotion:
    """A layered motion file (each of ``on_top`` a layer on ``loaded``) written and loaded back."""
    from motionkit.profiles import write_motion
    from motionkit.profiles.writer import string, value

    folder = target.parent
    lines = [
        header,
        "[motion]",
        f"name = {string(loaded.name + '-layered')}",
        f"robot = {string(_relative_to(loaded.robot.path, folder))}",
        f"base = {string(_relative_to(loaded.path, folder))}",
    ]
    for other in on_top:
        lines += ["", "[[layer]]", f"motion = {string(_relative_to(other.path, folder))}", f"mode = {string(mode)}"]
        if names:
            lines.append(f"mask = {value(names)}")
        lines += [
            f"{key} = {value(v)}"
            for key, v in (("weight", weight), ("offset_s", offset))
            if v != (1.0 if key == "weight" else 0.0)
        ]
        lines += [f"{key} = {value(v)}" for key, v in (("fade_in_s", fade_in), ("fade_out_s", fade_out)) if v]
    with bad_input_exits():
        return write_motion(target, "\n".join(lines) + "\n")


@app.command()
def blend(
    first: MotionArg,
    second: Annotated[Path, typer.Argument(help="The motion mixed in.", show_default=False)],
    weight: Annotated[
        float, typer.Option("--weight", parser=Number(0, 1), help="How much of the second: (1 - w) a + w b.")
    ] = 0.5,
    output: Annotated[Path, typer.Option("-o", "--output", help="The blended file to write.")] = Path("blended.toml"),
) -> None:
    """A fixed mix of two motions of the same joints, joint by joint: (1 - w) first + w second,
    written as a layered file (the second an override layer at the weight) that every command
    takes as it takes any motion."""
    from motionkit.files import output_target

    with bad_input_exits():
        target = output_target(output)
    loaded, other = load(first), load(second)
    outputs(output)
    _same_robot(loaded, other)
    if set(loaded.joints) != set(other.joints):
        bad_input(
            f"{second} drives {', '.join(other.joints)}, {first} drives {', '.join(loaded.joints)}: a blend mixes "
            "motions of the same joints (motionkit layer --mask mixes some)"
        )
    header = f"# Written by `motionkit blend`: {other.path.name} at {weight:g} into {loaded.path.name}."
    written = _write_layered(target, loaded, [other], header, "override", None, weight, 0.0, 0.0, 0.0)
    typer.echo(f"wrote {target}: {weight:g} of {other.name} into {loaded.name}, {written.duration_s:.3f} s", err=True)


@app.command()
def retime(
    motion: MotionArg,
    output: Annotated[Path | None, typer.Option("-o", "--output", help="Where to write (default: print).")] = None,
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Draw velocity and acceleration before and after (.png, .svg, .pdf).")
    ] = None,
) -> None:
    """Fit a motion to its limits, as fast as they allow: the keyframes at new times, or their
    own path on its time-optimal timing (a [timing] table). A sequence: its parts, each retimed
    and written beside the new sequence file."""
    from motionkit.files import output_target, resolve
    from motionkit.profiles import LayeredMotion, Motion, load_any, write_motion
    from motionkit.profiles.retiming import retimed_layered, retimed_motion, retimed_sequence, same_poses
    from motionkit.profiles.sequence import SequenceMotion

    with bad_input_exits():
        target = output_target(output) if output is not None else None
        if plot is not None:
            from motionkit.plot import check_output

            check_output(plot)
    loaded = load(motion)
    outputs(output, plot)  # none of them a file it read
    if isinstance(loaded, SequenceMotion) and target is None:
        bad_input(f"{motion} is a sequence: its parts are written beside it, so give -o NEW.sequence.toml")
    with bad_input_exits():
        if isinstance(loaded, Motion):
            files = [retimed_motion(loaded, target or resolve(loaded.path), motion.name)]
        elif isinstance(loaded, LayeredMotion):
            files = [retimed_layered(loaded, target or resolve(loaded.path), motion.name)]
        else:
            assert target is not None
            files = retimed_sequence(loaded, target)
        if target is None:
            load_any(loaded.path, text=files[0].text)  # what is printed loads, from where the motion is
            typer.echo(files[0].text, nl=False)
        for file in files if target is not None else []:
            if file.result is None and isinstance(loaded, SequenceMotion):  # the sequence, after its parts
                same_poses(loaded, load_any(file.path, text=file.text))
            written = write_motion(file.path, file.text)
            result = file.result
            detail = (
                ""
                if result is None
                else (f" (uniform {result.uniform_duration_s:.6g} s, lower bound {result.lower_bound_s:.6g} s)")
            )
            typer.echo(f"wrote {file.path}: {file.before_s:g} s -> {written.duration_s:.6g} s{detail}", err=True)
            if isinstance(written, Motion) and result is not None:
                _say_active(result, written)
    if plot is not None:
        from motionkit.plot import plot_retiming

        with bad_input_exits():
            after = written if target is not None else load_any(loaded.path, text=files[0].text)
            plot_retiming(loaded, after, plot)
        typer.echo(f"wrote {plot}", err=True)
    if target is None and files[0].result is not None and isinstance(loaded, Motion):
        result = files[0].result
        _say_active(result, loaded)
        typer.echo(
            f"{motion}: {files[0].before_s:g} s -> {result.duration_s:.6g} s "
            f"(uniform {result.uniform_duration_s:.6g} s, lower bound {result.lower_bound_s:.6g} s)",
            err=True,
        )


def _say_active(result: Retiming, motion: Motion) -> None:
    """Which limit bounds the pace between each pair of keyframes (one line)."""
    from motionkit.retime import active_limits

    units = {"velocity": "v", "acceleration": "a", "jerk": "j"}
    words = [f"{a.segment}-{a.segment + 1} {units[a.quantity]} {a.joint}" for a in active_limits(result, motion.limits)]
    typer.echo("limit reached, keyframe to keyframe: " + "; ".join(words), err=True)
