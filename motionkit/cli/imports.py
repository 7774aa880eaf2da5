"""``motionkit import``: motions from RoboPlus .mtn and CSV, robots from a URDF."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from motionkit.cli.app import (
    Number,
    bad_input,
    bad_input_exits,
    import_app,
)

if TYPE_CHECKING:
    pass


@import_app.command("mtn")
def import_mtn(
    source: Annotated[
        Path, typer.Argument(help="A RoboPlus Motion file (.mtn, version 1.00 or 1.01).", show_default=False)
    ],
    robot: Annotated[
        Path, typer.Option("--robot", help="The robot.toml whose ids the file drives.", show_default=False)
    ],
    out: Annotated[Path, typer.Option("--out", help="Folder for the motion files.", show_default=False)],
    method: Annotated[str, typer.Option(help="Interpolation method of the motions.")] = "monotone",
    skip_id: Annotated[
        list[int] | None,
        typer.Option(
            min=0, max=252, help="A servo id the file enables but the robot lacks: leave it out (repeatable)."
        ),
    ] = None,
) -> None:
    """One motion file per non-empty page (ticks to degrees through the robot's offsets and
    directions); pages that repeat or link on with NEXT also get a .sequence.toml."""
    from dataclasses import replace

    from motionkit.families import METHODS
    from motionkit.profiles import load_robot
    from motionkit.profiles.mtn import import_mtn as run
    from motionkit.profiles.mtn import parse_mtn

    if method not in METHODS:
        bad_input(f"unknown method {method!r}; valid methods: {', '.join(METHODS)}")
    with bad_input_exits():
        mtn = parse_mtn(source)
        if skip_id:
            unknown = sorted(set(skip_id) - set(mtn.enabled))
            if unknown:
                bad_input(f"--skip-id {unknown[0]}: {source.name} does not enable that id")
            mtn = replace(mtn, enabled=tuple(i for i in mtn.enabled if i not in skip_id))
        report = run(mtn, load_robot(robot), out, method)
    if not report.motions:  # exit 2 is one line: the first reason stands for the rest
        first = f" ({len(report.skipped)} skipped; the first, {report.skipped[0]})" if report.skipped else ""
        bad_input(f"{source}: no page could be imported{first}; nothing was written")
    typer.echo(f"{source.name}: {len(report.motions)} motions and {len(report.sequences)} sequences written to {out}")
    for line in report.skipped:
        typer.echo(f"skipped {line}", err=True)


@import_app.command("csv")
def import_csv(
    source: Annotated[
        Path,
        typer.Argument(help="CSV: a t_s column, then one column per joint, degrees.", show_default=False),
    ],
    robot: Annotated[Path, typer.Option("--robot", help="The robot.toml the joints belong to.", show_default=False)],
    output: Annotated[Path, typer.Option("-o", "--output", help="The motion file to write.", show_default=False)],
    method: Annotated[str, typer.Option(help="Interpolation method.")] = "natural",
    period: Annotated[
        float | None, typer.Option(parser=Number(1e-3, 1e6, "s"), help="Make it a loop with this period, s.")
    ] = None,
    tolerance: Annotated[
        float | None,
        typer.Option(
            "--tolerance-deg",
            parser=Number(0, 360, "deg", above=True),
            help="Keep only the rows the curve needs to pass within this of every row (a dense recording).",
        ),
    ] = None,
) -> None:
    """A motion file from a CSV of keyframes; it is checked by loading before it is written."""
    from motionkit.families import METHODS
    from motionkit.files import output_target
    from motionkit.profiles import load_robot, write_motion
    from motionkit.profiles.csv_import import lines_of, motion_from_csv, read_columns, reduced

    if method not in METHODS:
        bad_input(f"unknown method {method!r}; valid methods: {', '.join(METHODS)}")
    with bad_input_exits():
        bot = load_robot(robot)
        columns = read_columns(source, bot)
        rows = len(columns.times_s)
        target = output_target(output)  # after the inputs are read: never one of them
        if tolerance is not None:
            columns = reduced(columns, tolerance, method, period)
        text = motion_from_csv(columns, source, bot, target, method, period is not None, period).render()
        with lines_of(source, target, columns):
            write_motion(output, text)
    kept = (
        f"{len(columns.times_s)} of {rows} rows as keyframes, within {tolerance:g} deg of every row"
        if tolerance
        else f"{rows} keyframes"
    )
    typer.echo(f"wrote {output}: {kept}, {len(columns.joints)} joints")


@import_app.command("urdf")
def import_urdf(
    source: Annotated[Path, typer.Argument(help="The robot's URDF.", show_default=False)],
    out: Annotated[Path, typer.Option("--out", help="The robot.toml to write.", show_default=False)],
    model: Annotated[
        str | None,
        typer.Option(help="Servo model of every joint the motor map gives none (docs/formats.md lists the models)."),
    ] = None,
    motor_map: Annotated[
        Path | None,
        typer.Option(
            "--motor-map", help="Motor map XML: per URDF joint its servo id, swap, offset, model (docs/formats.md)."
        ),
    ] = None,
    ids: Annotated[
        str | None,
        typer.Option(
            help="Servo ids, comma-separated, one per revolute or continuous joint in the order the URDF lists them."
        ),
    ] = None,
    skip: Annotated[
        str | None, typer.Option(help="URDF joints to leave out (no servo), comma-separated; with --ids.")
    ] = None,
    id_offset: Annotated[int, typer.Option(min=-252, max=252, help="Added to every id of the motor map.")] = 0,
    protocol: Annotated[
        int | None, typer.Option(min=1, max=2, help="Dynamixel protocol (default: the models').")
    ] = None,
    baud: Annotated[int, typer.Option(min=1, help="Baud rate of the bus.")] = 1_000_000,
    max_velocity_deg_s: Annotated[
        float | None,
        typer.Option(
            parser=Number(1e-3, 1e6, "deg/s"), help="Velocity limit cap (default: 85 % of each model's no-load speed)."
        ),
    ] = None,
    max_acceleration_deg_s2: Annotated[
        float, typer.Option(parser=Number(1e-3, 1e8, "deg/s^2"), help="Every joint's acceleration limit.")
    ] = 3000.0,
) -> None:
    """A robot.toml from a URDF: joint names, position and velocity limits from the URDF, ids,
    directions, offsets and models from a motor map (or --ids); it keeps the URDF's path for kinematics."""
    from motionkit.bus.physics import velocity_cap
    from motionkit.files import output_target
    from motionkit.kinematics import load_urdf
    from motionkit.profiles import write_robot
    from motionkit.profiles.urdf_import import motors_from_ids, read_motor_map, robot_text, servo_joints
    from motionkit.servo_models import ServoModel, lookup

    if (motor_map is None) == (ids is None):
        bad_input("give one of --motor-map FILE.xml or --ids 1,2,3 (one servo id a URDF joint)")
    if skip is not None and motor_map is not None:
        bad_input("--skip goes with --ids: a motor map leaves out the joints it does not name")

    by_model = velocity_cap(max_velocity_deg_s)

    def cap(servo: ServoModel) -> float:
        return by_model(servo.name)

    left: list[str] = []
    with bad_input_exits():
        target = output_target(out)
        servo = lookup(model) if model is not None else None
        description = load_urdf(source)
        if motor_map is not None:
            motors = read_motor_map(motor_map, id_offset)
        else:
            assert ids is not None
            try:
                numbers = [int(v) for v in ids.split(",")]
            except ValueError:
                bad_input(f"--ids must be whole numbers separated by commas, got {ids[:40]!r}")
            skipped = [n.strip() for n in skip.split(",") if n.strip()] if skip else []
            motors = motors_from_ids(description, numbers, skipped)
            left = servo_joints(description, skipped)[1]
            if servo is None:
                bad_input("--ids needs --model: the servo model of every joint")
        names = [source.name, *([motor_map.name] if motor_map is not None else [])]
        text = robot_text(
            description, source, target, motors, servo, protocol, baud, cap, max_acceleration_deg_s2, names
        )
        robot = write_robot(out, text)
    kinds = ", ".join(sorted({j.model.name for j in robot.joints}))
    typer.echo(
        f"wrote {out}: {len(robot.joints)} joints of {robot.name!r}, {kinds}, ids {[j.id for j in robot.joints]}"
    )
    if left:
        typer.echo(f"left out (no servo): {', '.join(left)}")
