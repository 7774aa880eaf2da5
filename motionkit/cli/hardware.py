"""Commands on servos, real, emulated or simulated: play, simulate, scan, record, emulate."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import numpy as np
import typer

from motionkit.bus.dynamixel.protocol import AX_FIRMWARE, X_FIRMWARE
from motionkit.cli.app import (
    EXIT_INTERRUPTED,
    EXIT_LIMIT,
    EXIT_OK,
    EXIT_SIGNALLED,
    FRACTION,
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
    say,
)

if TYPE_CHECKING:
    from motionkit.curve import PiecewisePolynomial
    from motionkit.errors import MotionkitError
    from motionkit.live import LiveRobot, Move, MoveReport
    from motionkit.player import PlayReport
    from motionkit.profiles import AnyMotion, Robot


def _hardware_error(text: str) -> tuple[int, int, float]:
    """``ID:BITS@SECONDS``, e.g. ``5:0x20@2.0``: servo 5 reports an overload 2 s in."""
    try:
        head, _, at = text.partition("@")
        servo_id, _, bits = head.partition(":")
        parsed = int(servo_id), int(bits, 0), float(at or 0.0)
    except ValueError:
        parsed = (-1, -1, math.nan)
    if not (0 <= parsed[0] <= 252 and 0 <= parsed[1] <= 255 and 0 <= parsed[2] <= 1e6):
        bad_input(
            f"--hardware-error takes ID:BITS@SECONDS (e.g. 5:0x20@2.0; id 0..252, bits 0..0xFF, "
            f"0..1e6 s), got {text[:40]!r}"
        )
    return parsed


def _watchdog_trip(text: str) -> tuple[int, float]:
    """``ID@SECONDS``, e.g. ``5@2.0``: servo 5's bus watchdog trips 2 s in."""
    try:
        servo_id, _, at = text.partition("@")
        parsed = int(servo_id), float(at or 0.0)
    except ValueError:
        parsed = (-1, math.nan)
    if not (0 <= parsed[0] <= 252 and 0 <= parsed[1] <= 1e6):
        bad_input(f"--watchdog-trip takes ID@SECONDS (e.g. 5@2.0; id 0..252, 0..1e6 s), got {text[:40]!r}")
    return parsed


def _start_pose(text: str, robot: Robot) -> list[float]:
    """``--start-deg``: one angle a joint, degrees, comma-separated, each within its servo's range; radians."""
    try:
        degrees = [float(v) for v in text.split(",")]
    except ValueError:
        bad_input(f"--start-deg must be numbers separated by commas, got {text[:40]!r}")
        raise
    if len(degrees) != len(robot.joints):
        bad_input(f"--start-deg needs {len(robot.joints)} angles, one per joint; got {len(degrees)}")
    for joint, value in zip(robot.joints, degrees, strict=True):
        low, high = math.degrees(joint.model.min_rad), math.degrees(joint.model.max_rad)
        if not low <= value <= high:  # NaN too
            bad_input(f"--start-deg: {joint.name} at {value:g} deg is outside its servo's range {low:g}..{high:g} deg")
    return [math.radians(v) for v in degrees]


def _player_header(loaded: AnyMotion, rate: float) -> list[str]:
    return [
        f"motionkit play: motion {loaded.name!r} ({loaded.path}), robot {loaded.robot.name!r} ({loaded.robot.path})",
        f"rate {rate:g} Hz; times in s from the start; angles in deg (cmd: commanded goal, meas: measured)",
    ]


def _report_play(report: PlayReport) -> None:
    lead = "\n" if sys.stderr.isatty() else ""  # ends the progress line rewritten in place
    typer.echo(f"{lead}{report.outcome}: {report.message}", err=True)
    typer.echo(f"{report.goals_sent} goals in {report.duration_s:.2f} s; {report.stats.summary()}", err=True)
    if report.scheduling:
        typer.echo(f"the loop ran under {report.scheduling}", err=True)
    if report.gaps:
        typer.echo(
            f"{report.gaps} gap(s) in the goals (the host stalled or the bus retried): each time the servos were "
            "taken at rest at the last goal, and the motion went on from there, later by the gap",
            err=True,
        )
    worst = int(np.argmax(report.max_tracking_rad)) if report.names else 0
    if report.names:
        typer.echo(
            f"tracking: worst {math.degrees(report.max_tracking_rad[worst]):.1f} deg ({report.names[worst]}), "
            f"RMS up to {math.degrees(report.rms_tracking_rad.max()):.1f} deg",
            err=True,
        )


@app.command()
def play(
    motion: MotionArg,
    port: Annotated[str | None, typer.Option(help="Serial port of the servos (default: an emulated chain).")] = None,
    rate: Annotated[float, typer.Option(parser=RATE, help="Setpoints per second, Hz.")] = 200.0,
    loops: Annotated[int, typer.Option(min=1, max=1_000_000, help="Periods of a looping motion.")] = 1,
    forever: Annotated[bool, typer.Option(help="Loop until Ctrl-C.")] = False,
    speed: Annotated[
        float,
        typer.Option(parser=Number(0.01, 100), help="Play faster (>1) or slower (<1); refused if it breaks a limit."),
    ] = 1.0,
    log: Annotated[
        Path | None, typer.Option(help="Telemetry CSV: per cycle, commanded and measured positions.")
    ] = None,
    torque_off: Annotated[bool, typer.Option(help="Torque off at the end (default: hold).")] = False,
    trace: Annotated[Path | None, typer.Option(help="With the emulated chain: its instruction trace (JSONL).")] = None,
    start_deg: Annotated[
        str | None,
        typer.Option(help="With the emulated chain: where its joints rest at the start, degrees, comma-separated."),
    ] = None,
    read_every: Annotated[
        int | None, typer.Option(min=1, help="Read the servos every k-th cycle (default: as often as the bus allows).")
    ] = None,
    realtime: Annotated[
        bool,
        typer.Option(help="Ask the OS for real-time scheduling (SCHED_FIFO, memory locked) where it permits it."),
    ] = True,
) -> None:
    """Play a motion on servos: from where the robot is, smoothly, within limits; Ctrl-C stops it
    smoothly (exit 130). Without --port it plays on the built-in emulated chain, in real time,
    through the real SDK."""
    import signal

    from motionkit.curve import JointCurve
    from motionkit.files import output_target
    from motionkit.live import connect
    from motionkit.stream import check_loops

    with bad_input_exits():
        for option in (log, trace):
            if option is not None:
                output_target(option)
    loaded = load(motion)
    outputs(log, trace)  # none of them a file it read
    extra = _emulator_args(port, trace, start_deg, loaded.robot)
    curve = loaded.curve().time_scaled(1.0 / speed) if speed != 1.0 else loaded.curve()
    _refuse_a_breach(curve, loaded, speed)
    with bad_input_exits():
        check_loops(curve.periodic, None if forever else loops, "--loops ", "--forever")
    signalled: list[int] = []
    signal.signal(signal.SIGINT, lambda number, _frame: signalled.append(number))
    signal.signal(signal.SIGTERM, lambda number, _frame: signalled.append(number))
    with bad_input_exits():
        robot = connect(
            loaded.robot,
            port,
            rate_hz=rate,
            torque_off_at_exit=torque_off,
            log=log,
            read_every=read_every,
            emulator_args=extra,
            log_header=_player_header(loaded, rate),
            realtime=realtime,
        )
    with robot:
        typer.echo(f"playing on {robot.port}", err=True)
        typer.echo(f"the loop runs under {robot.scheduling}", err=True)
        for note in robot.notes:
            typer.echo(note, err=True)
        if robot.read_every > 1:
            typer.echo(
                f"reading the servos every {robot.read_every} cycles: at {rate:g} Hz the bus has no time for more",
                err=True,
            )
        move = robot.play(JointCurve(curve, loaded.joints), loops=None if forever else loops)
        done = _wait_saying_how_far(robot, move, curve.duration_s, None if forever else loops, signalled)
    if robot.report is None:  # the loop's process ended without a report: killed, say
        say(done if isinstance(done, Exception) else "the live robot's loop process ended without a report")
        raise typer.Exit(EXIT_LIMIT)
    report = _ended(robot.report, done if not isinstance(done, Exception) else None, signalled)
    _report_play(report)
    if signalled:
        raise typer.Exit(EXIT_INTERRUPTED if signalled[0] == signal.SIGINT else EXIT_SIGNALLED + signalled[0])
    finish(report.ok)


def _emulator_args(port: str | None, trace: Path | None, start_deg: str | None, robot: Robot) -> list[str]:
    """The emulated chain's options, for the chain ``play`` starts without a port; refused (exit
    2) with a real port, where they would do nothing."""
    if port is not None:
        given = [name for name, value in (("--trace", trace), ("--start-deg", start_deg)) if value is not None]
        if given:
            bad_input(f"{' and '.join(given)} go with the emulated chain (no --port), not with --port {port}")
        return []
    if start_deg is not None:
        _start_pose(start_deg, robot)  # checked here, in the file's words
    return [*(["--trace", str(trace)] if trace else []), *([f"--start-deg={start_deg}"] if start_deg else [])]


def _wait_saying_how_far(
    robot: LiveRobot, move: Move, period_s: float, loops: int | None, signalled: list[int]
) -> MoveReport | MotionkitError | None:
    """Wait for ``move`` to end (its report), a signal (None) or a fault (the error), a progress
    line on stderr every half second: rewritten in place on a terminal, one after another in a
    file or a pipe."""
    from motionkit.errors import MotionkitError

    terminal = sys.stderr.isatty()
    lead = "\r" if terminal else ""
    while not signalled:
        try:
            return move.wait(0.5)
        except TimeoutError:
            t, worst, cycles, _ = robot.progress()
            typer.echo(
                f"{lead}t {t:7.2f} s  loop "
                f"{min(t / period_s, math.inf if loops is None else loops) + 1:5.1f}  "
                f"cycles {cycles:7d}  worst tracking {math.degrees(worst):5.1f} deg",
                err=True,
                nl=not terminal,
            )
        except MotionkitError as err:
            return err  # a fault (the loop has stopped smoothly; its report says what), or the loop gone
    return None


def _ended(report: PlayReport, done: MoveReport | None, signalled: list[int]) -> PlayReport:
    """The session's report, saying how it ended where the loop could not know: a signal, or the
    motion run to its end (a fault says itself)."""
    import dataclasses
    import signal

    if report.outcome == "fault":
        return report
    if signalled:
        return dataclasses.replace(report, outcome="stopped", message=f"{signal.Signals(signalled[0]).name} received")
    if done is not None and done.outcome == "completed":
        return dataclasses.replace(report, outcome="completed", message="the motion ran to its end")
    return report


def _refuse_a_breach(curve: PiecewisePolynomial, loaded: AnyMotion, speed: float = 1.0) -> None:
    """Exit 1, as ``check`` does and in its words, when ``curve`` breaks a limit: nothing is sent."""
    from motionkit.limits import check_limits
    from motionkit.profiles.report import violation_words

    broken = check_limits(curve, loaded.limits)
    if not broken.ok:
        at = f" at speed {speed:g}" if speed != 1.0 else ""
        say(f"{loaded.path}{at} breaks a limit: {violation_words(broken.violations[0])}; nothing was sent")
        raise typer.Exit(EXIT_LIMIT)


@app.command()
def simulate(
    motion: MotionArg,
    loops: Annotated[int, typer.Option(min=1, max=10_000, help="Periods of a looping motion.")] = 1,
    rate: Annotated[float, typer.Option(parser=RATE, help="Setpoints per second, Hz.")] = 200.0,
    plot: Annotated[Path | None, typer.Option(help="Plot commanded vs simulated positions and tracking error.")] = None,
) -> None:
    """The player on the in-process servo model, in fast-forward time: a report for a robot
    project's CI. Exit 1 on a limit or tracking breach."""
    import io

    from motionkit.bus.sim import SimBus
    from motionkit.errors import PlayError
    from motionkit.player import play as run
    from motionkit.scheduler import FakeClock
    from motionkit.stream import check_loops

    if plot is not None:
        from motionkit.plot import check_output

        with bad_input_exits():
            check_output(plot)
    loaded = load(motion)
    outputs(plot)  # none of them a file it read
    with bad_input_exits():
        check_loops(loaded.loop, loops, "--loops ")
    _refuse_a_breach(loaded.curve(), loaded)
    clock = FakeClock()
    bus = SimBus(loaded.robot, clock=clock.now)
    log = io.StringIO()
    with bus:
        try:
            report = run(
                loaded,
                bus,
                None,
                rate,
                loops,
                clock=clock,
                log=log,
                log_header=_player_header(loaded, rate),
            )
        except PlayError as err:
            bad_input(str(err))
    typer.echo(f"{motion}: simulated {report.duration_s:.2f} s ({loops} loop(s)) on the servo model", err=True)
    _report_play(report)
    if plot is not None:
        from motionkit.plot import plot_telemetry

        with bad_input_exits():
            plot_telemetry(log.getvalue(), loaded.joints, plot)
        typer.echo(f"wrote {plot}", err=True)
    finish(report.ok)


@app.command()
def scan(
    port: Annotated[str | None, typer.Option(help="Serial port to scan (default: list the ports).")] = None,
    baud: Annotated[list[int] | None, typer.Option(min=1, help="Baud rate to try (repeatable).")] = None,
    protocol: Annotated[int, typer.Option(min=1, max=2, help="Dynamixel protocol, 1 or 2.")] = 2,
) -> None:
    """List serial ports; or ping every id on one and show model, firmware, return delay, errors,
    the latency timer and the highest loop rate the chain allows."""
    from motionkit.bus.dynamixel import scan as scanner
    from motionkit.files import shipped

    if port is None:
        ports = scanner.serial_ports()
        if not ports:
            typer.echo("no serial ports found; is the adapter plugged in? To try without hardware:")
            typer.echo(f"  motionkit emulate --robot {shipped('hexapod/robot.toml')}   (prints a port to scan)")
            return
        for device, description, latency in ports:
            timer = f", latency timer {latency} ms" if latency is not None else ""
            typer.echo(f"{device}  {description}{timer}")
        return
    bauds = baud or ([1_000_000, 57_600] if protocol == 2 else [1_000_000])
    with bad_input_exits():
        found = scanner.scan(port, bauds, protocol, progress=lambda m: typer.echo(m, err=True))
    typer.echo(scanner.render(port, found, protocol))
    finish(bool(found))


@app.command()
def record(
    robot: Annotated[Path, typer.Option("--robot", help="The robot.toml of the servos.", show_default=False)],
    port: Annotated[str, typer.Option(help="Serial port of the servos.", show_default=False)],
    output: Annotated[Path, typer.Option("-o", "--output", help="The motion file to write.", show_default=False)],
    spacing: Annotated[
        float, typer.Option(parser=SECONDS, help="Seconds between keyframes; 0: timed by your presses.")
    ] = 1.0,
    method: Annotated[str, typer.Option(help="Interpolation method of the motion written.")] = "quintic",
    loop: Annotated[bool, typer.Option(help="A loop: back to the first pose one spacing after the last.")] = False,
    torque_at_end: Annotated[
        str, typer.Option(help="restore (each servo as it was), on (hold where they are) or off.")
    ] = "restore",
    yes: Annotated[bool, typer.Option("--yes", help="Do not ask before the torque goes off.")] = False,
) -> None:
    """Teach mode: torque off so the robot can be posed by hand; Enter captures a keyframe, u
    undoes, q finishes. The file is written atomically, then checked against the limits
    (exit 1, with why, when the motion breaks one; the file is kept)."""
    from motionkit.bus.dynamixel import DynamixelBus
    from motionkit.errors import BusError
    from motionkit.families import METHODS
    from motionkit.files import output_target
    from motionkit.profiles import load_robot
    from motionkit.profiles.report import render_violation
    from motionkit.record import TORQUE_AT_END, Recording, set_torque_at_end, teach

    if output.suffix != ".toml":
        bad_input(f"-o {output}: a motion file ends in .toml")
    if method not in METHODS:
        bad_input(f"--method {method!r} is not a method; `motionkit methods` lists them")
    if torque_at_end not in TORQUE_AT_END:
        bad_input(f"--torque-at-end takes restore, on or off, got {torque_at_end!r}")
    if loop and spacing == 0:
        bad_input("--loop needs a --spacing: the loop closes one spacing after the last keyframe")
    with bad_input_exits():
        loaded = load_robot(robot)
        output_target(output)  # checked before the session: never the robot file it reads
        bus = DynamixelBus(loaded, port).__enter__()
    recording = Recording(loaded, spacing or None)
    failed: str | None = None
    try:
        with bad_input_exits():
            was_on = [bool(bus.read_register(j.name, "Torque Enable")) for j in loaded.joints]
            if not yes:
                typer.echo(
                    f"the torque of {len(loaded.joints)} servos goes off now: hold the robot so it cannot fall. "
                    "Enter to go on, q to quit"
                )
                answer = sys.stdin.readline()
                if not answer or answer.strip().lower() in ("q", "quit"):  # the end of the input quits too
                    typer.echo("nothing changed")
                    raise typer.Exit(EXIT_OK)
            bus.torque(False)
        try:
            teach(bus, recording, sys.stdin, typer.echo)
        except BusError as err:  # the chain went away mid-session: keep what was captured
            failed = str(err)
            say(f"{err}; keeping the {len(recording.poses_rad)} keyframes captured")
        try:
            typer.echo(set_torque_at_end(bus, torque_at_end, was_on))
        except BusError as err:
            failed = str(err)
            say(f"setting the torque at the end failed: {err}")
    finally:
        bus.close()
    count = len(recording.poses_rad)
    if count < 2:
        say(f"a motion needs 2 keyframes or more, {count} captured: nothing written")
        raise typer.Exit(EXIT_LIMIT)
    with bad_input_exits():
        doc = recording.save(output, method, loop)
    if not doc["ok"]:
        typer.echo(f"wrote {output}, but it breaks a limit: {render_violation(doc['violations'][0])}", err=True)
        typer.echo(
            f"slower keyframes fix that: `motionkit retime {output}` fits the times to the limits "
            "(or record with a larger --spacing)",
            err=True,
        )
        raise typer.Exit(EXIT_LIMIT)
    typer.echo(f"wrote {output}: {count} keyframes, within every limit (`motionkit check` passes)")
    if failed:
        raise typer.Exit(EXIT_LIMIT)


@app.command()
def puppet(
    robot: Annotated[Path, typer.Argument(help="The follower's robot.toml.", show_default=False)],
    leader: Annotated[str, typer.Option(help="Serial port of the leader chain (posed by hand).", show_default=False)],
    leader_robot: Annotated[
        Path | None, typer.Option(help="The leader's robot.toml (default: the follower's).")
    ] = None,
    follower: Annotated[
        str | None, typer.Option(help="Serial port of the follower (default: an emulated chain; sim: the model).")
    ] = None,
    rate: Annotated[float, typer.Option(parser=Number(1, 1000, "Hz"), help="Leader readings a second.")] = 50.0,
    duration: Annotated[
        float | None, typer.Option(parser=Number(0, 1e6, "s", above=True), help="Seconds (default: until Ctrl-C).")
    ] = None,
    record: Annotated[Path | None, typer.Option(help="Save the follower's session as this motion file.")] = None,
    tolerance_deg: Annotated[
        float, typer.Option(parser=Number(0.001, 45, "deg"), help="With --record: keyframes within this of it.")
    ] = 0.5,
    log: Annotated[Path | None, typer.Option(help="The follower's telemetry CSV.")] = None,
    trace: Annotated[Path | None, typer.Option(help="With the emulated follower: its instruction trace.")] = None,
) -> None:
    """Puppeteering: a leader chain with its torque off, posed by hand, drives the follower live
    (joints by name), each reading a target the follower reaches within its limits; Ctrl-C or
    --duration ends it, the follower stopping smoothly where it is. --record saves the session."""
    import signal

    from motionkit.bus.dynamixel import DynamixelBus
    from motionkit.files import output_target
    from motionkit.live import connect
    from motionkit.profiles import load_robot
    from motionkit.puppet import puppeteer, shared_joints

    if record is not None and record.suffix != ".toml":
        bad_input(f"--record {record}: a motion file ends in .toml")
    with bad_input_exits():
        for option in (record, log, trace):
            if option is not None:
                output_target(option)
        followed = load_robot(robot)
        leading = load_robot(leader_robot) if leader_robot is not None else followed
        shared_joints(leading, followed)
    outputs(record, log, trace)
    extra = _emulator_args(follower, trace, None, followed)
    signalled: list[int] = []
    signal.signal(signal.SIGINT, lambda number, _frame: signalled.append(number))
    signal.signal(signal.SIGTERM, lambda number, _frame: signalled.append(number))
    with bad_input_exits():
        bus = DynamixelBus(leading, leader).__enter__()
    try:
        with bad_input_exits():
            live = connect(followed, follower, log=log, emulator_args=extra)
        with live:
            typer.echo(
                f"following the leader at {leader} with {live.port}; its torque is off: pose it by hand", err=True
            )
            terminal = sys.stderr.isatty()
            said = [0.0]

            def progress(t: float, leader_rad: np.ndarray, follower_rad: np.ndarray) -> None:
                if t - said[0] >= 0.5:
                    said[0] = t
                    lag = math.degrees(float(np.abs(leader_rad - follower_rad).max()))
                    typer.echo(
                        f"{chr(13) if terminal else ''}t {t:7.2f} s  lag {lag:5.1f} deg", err=True, nl=not terminal
                    )

            recording = live.record(rate_hz=min(rate, 100.0)) if record is not None else None
            if recording is not None:
                recording.__enter__()
            try:
                report = puppeteer(
                    bus,
                    leading,
                    live,
                    rate_hz=rate,
                    duration_s=duration,
                    stop=lambda: bool(signalled),
                    progress=progress,
                )
            finally:
                if recording is not None:
                    recording.__exit__(None, None, None)
            if terminal:
                typer.echo("", err=True)
            saved = None
            if recording is not None and record is not None and report.readings >= 2:
                with bad_input_exits():
                    saved = recording.save(record, tolerance_deg)
    finally:
        bus.__exit__(None, None, None)
    typer.echo(
        f"{report.outcome}: {report.message}; {report.readings} leader readings, "
        f"worst lag {math.degrees(report.worst_lag_rad):.1f} deg"
    )
    for name, beyond in report.beyond_rad.items():
        typer.echo(
            f"{name}: the leader went {math.degrees(beyond):.1f} deg past the follower's range; held at its edge"
        )
    if saved is not None and record is not None:
        stretched = saved.get("stretched_by", 1.0)
        typer.echo(
            f"recorded {record}" + ("" if stretched == 1.0 else f" (slowed {stretched:.3f} x to keep the limits)")
        )
        for gap in saved.get("slowed_at_gaps", []):
            typer.echo(
                f"the session's gap in the goals at {gap['at_s']:.2f} s (the host stalled) takes "
                f"{gap['extra_s']:.3f} s more in the take: the robot stood still there, and a curve within the "
                "limits needs time to stop"
            )
        if not saved.get("ok", False):
            from motionkit.profiles.report import render_violation

            broken = [render_violation(v) for v in saved.get("violations", [])[:1]]
            say(f"the recording breaks a limit{': ' + broken[0] if broken else ''}; the file is kept")
            raise typer.Exit(EXIT_LIMIT)
    if signalled:
        raise typer.Exit(EXIT_INTERRUPTED if signalled[0] == signal.SIGINT else EXIT_SIGNALLED + signalled[0])
    finish(report.ok)


@app.command()
def emulate(
    robot: Annotated[Path, typer.Option("--robot", help="The robot.toml whose servos to emulate.", show_default=False)],
    baud: Annotated[int | None, typer.Option(help="Baud rate (default: the robot's).")] = None,
    trace: Annotated[
        Path | None, typer.Option(help="Write every instruction received, decoded, to this JSONL file.")
    ] = None,
    drop: Annotated[float, typer.Option(parser=FRACTION, help="Fraction of replies to drop.")] = 0.0,
    corrupt: Annotated[float, typer.Option(parser=FRACTION, help="Fraction of replies whose CRC to corrupt.")] = 0.0,
    silence: Annotated[
        list[int] | None, typer.Option(min=0, max=252, help="A servo id that never answers (repeatable).")
    ] = None,
    late: Annotated[
        float, typer.Option(parser=FRACTION, help="Fraction of replies to send late (see --late-ms).")
    ] = 0.0,
    late_ms: Annotated[
        float, typer.Option(parser=Number(0, 60_000, "ms"), help="How late a late reply comes, ms.")
    ] = 50.0,
    faults_from: Annotated[
        float,
        typer.Option(
            parser=Number(0, 1e6, "s"),
            help="Seconds after the start when --drop, --corrupt, --late and --silence begin, and from which "
            "--hardware-error times count (a 'faults' line on input begins them at once).",
        ),
    ] = 0.0,
    hardware_error: Annotated[
        list[str] | None,
        typer.Option(help="ID:BITS@SECONDS: raise a hardware error that long after the faults begin (repeatable)."),
    ] = None,
    watchdog_trip: Annotated[
        list[str] | None,
        typer.Option(
            help="ID@SECONDS: trip that servo's armed bus watchdog that long after the faults begin, as a line that "
            "lost the goals would (repeatable)."
        ),
    ] = None,
    start_deg: Annotated[str | None, typer.Option(help="Comma-separated start pose, degrees, robot order.")] = None,
    seed: Annotated[int, typer.Option(help="Seed of the fault injection.")] = 0,
    firmware: Annotated[
        int | None,
        typer.Option(
            min=1,
            max=255,
            help=f"Firmware version the servos report (default: {X_FIRMWARE} for X, {AX_FIRMWARE} for AX).",
        ),
    ] = None,
    wire_time: Annotated[bool, typer.Option(help="Let packets take their time on the line.")] = True,
    bus: Annotated[
        str | None, typer.Option(help="The bus whose chain to serve, of a robot with several ([[bus]] name).")
    ] = None,
    realtime: Annotated[
        bool, typer.Option(help="Ask real-time scheduling (SCHED_FIFO, memory locked), as hardware would have.")
    ] = True,
) -> None:
    """Serve a chain of emulated servos on a pseudo-terminal; prints its device path first.
    Type `hand ID DEG` (one per line) to pose a limp servo's joint by hand."""
    from dataclasses import replace

    from motionkit.bus.dynamixel.protocol import register_for_baud
    from motionkit.emulator.chain import Faults
    from motionkit.emulator.server import serve
    from motionkit.files import output_target
    from motionkit.profiles import load_robot

    with bad_input_exits():
        whole = load_robot(robot)
        if bus is None and len(whole.buses) > 1:
            names = ", ".join(b.name for b in whole.buses)
            bad_input(f"{robot} has {len(whole.buses)} buses ({names}): --bus NAME says which chain to emulate")
        loaded = whole.on_bus(bus) if bus is not None else whole
    if baud is not None:
        if baud <= 0:
            bad_input(f"--baud must be > 0, got {baud}")
        loaded = replace(loaded, buses=(replace(loaded.bus, baud=baud),))
    try:
        register_for_baud(loaded.protocol, loaded.baud)
    except ValueError as error:
        bad_input(str(error))
    # the start pose is the whole robot's, in robot order; a chain takes its bus's joints
    start = None if start_deg is None else _start_pose(start_deg, whole)
    if start is not None and bus is not None:
        start = [start[k] for k in whole.bus_indices(bus)]
    with bad_input_exits():
        if trace is not None:
            output_target(trace)
    faults = Faults(
        drop,
        corrupt,
        frozenset(silence or ()),
        tuple(_hardware_error(h) for h in hardware_error or ()),
        seed,
        faults_from,
        late,
        late_ms / 1e3,
        tuple(_watchdog_trip(w) for w in watchdog_trip or ()),
    )
    typer.echo(
        f"emulating {len(loaded.joints)} servos of {loaded.name!r} at {loaded.baud} baud; Ctrl-C stops", err=True
    )
    stdin = sys.stdin.fileno() if sys.stdin is not None and not sys.stdin.closed else None
    serve(
        loaded,
        faults,
        trace,
        wire_time,
        start,
        announce=sys.stdout,
        firmware=firmware,
        commands=stdin,
        realtime=realtime,
    )
