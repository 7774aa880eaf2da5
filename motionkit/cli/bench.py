"""``motionkit bench``: each benchmark against a reference measured in the same run."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from motionkit.bench.report import verdict
from motionkit.cli.app import (
    EXIT_LIMIT,
    RATE,
    SECONDS,
    Number,
    bad_input,
    bad_input_exits,
    bench_app,
    finish,
    load,
    say,
)
from motionkit.files import shipped

if TYPE_CHECKING:
    from motionkit.profiles import AnyMotion

# the defaults: files shipped with motionkit, so every benchmark runs wherever it is installed
# (resolved when a command runs: finding them at start-up would cost every command 13 ms)
_SHOWN = "the shipped %s"


@bench_app.command("engine")
def bench_engine(
    repeat: Annotated[int, typer.Option(min=1, help="Timed runs per workload (the median is reported).")] = 7,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object instead of a table.")] = False,
) -> None:
    """Fit and sample a 60 s, 18-joint periodic gait; stream it; check 1,000 segments exactly."""
    from motionkit.bench.engine import engine_rows, render

    if not as_json:
        typer.echo("measuring (each workload runs against its reference in this same process)...", err=True)
    rows = engine_rows(repeat=repeat)
    if as_json:
        typer.echo(
            json.dumps(
                [
                    {
                        "workload": r.name,
                        "ours_s": r.ours_s,
                        "reference": r.reference_name,
                        "reference_s": r.reference_s,
                        "ratio": r.ratio,
                        "target": r.target,
                        "met": r.passed,
                    }
                    for r in rows
                ],
                indent=2,
            )
        )
    else:
        typer.echo(render(rows))
    finish(not any(r.passed is False for r in rows))


@bench_app.command("import")
def bench_import(
    runs: Annotated[
        int, typer.Option(min=1, max=1000, help="Fresh interpreters a statement (the median is reported).")
    ] = 9,
) -> None:
    """What `import motionkit` costs, beside `import numpy`, in fresh interpreters."""
    from motionkit.bench.startup import import_met, import_rows, render_import

    typer.echo(f"importing in {runs} fresh interpreters each...", err=True)
    rows = import_rows(runs)
    typer.echo(render_import(rows))
    finish(import_met(rows))


@bench_app.command("bus")
def bench_bus(
    robot: Annotated[
        Path | None,
        typer.Option("--robot", help="Robot whose chain to emulate.", show_default=_SHOWN % "hexapod/robot.toml"),
    ] = None,
    seconds: Annotated[
        float, typer.Option(parser=Number(0.2, 3600, "s"), help="Seconds of cycles per measurement.")
    ] = 2.0,
    baud: Annotated[list[int] | None, typer.Option(min=1, help="Baud rates to measure (repeatable).")] = None,
    split: Annotated[
        bool, typer.Option(help="Also the robot's servos on two buses against one, driven in lockstep.")
    ] = True,
) -> None:
    """Sync write, and sync write + fast sync read, on the emulated chain, beside the wire ceiling;
    the host's own work per cycle; one bus of all the servos against two buses of half each."""
    robot = robot or shipped("hexapod/robot.toml")
    import tempfile

    from motionkit.bench.bus import SPLIT_TARGET, bus_rows, render_bus, render_split, split_met, split_robot, split_rows
    from motionkit.bench.play import host_cycle_us
    from motionkit.profiles import load_robot

    with bad_input_exits():
        rows = bus_rows(str(robot), tuple(baud or (1_000_000, 4_000_000)), seconds)
        host = host_cycle_us(str(robot))
    typer.echo(render_bus(rows))
    met = host <= 250
    typer.echo(
        f"host work per write + fast sync read cycle, the port answering at once: {host:.0f} us "
        f"(target <= 250 us: {verdict(met)})"
    )
    if split:
        typer.echo("\ntwo buses against one ...", err=True)
        with bad_input_exits(), tempfile.TemporaryDirectory() as folder:
            whole = load_robot(robot)
            halves = split_robot(whole, Path(folder))
            table = split_rows(whole, halves, seconds)
        typer.echo(render_split(table))
        ok = split_met(table)
        typer.echo(f"two buses on the wire model: target >= {SPLIT_TARGET:g} x one bus: {verdict(ok)}")
        met = met and ok
    finish(met)


@bench_app.command("moves")
def bench_moves(
    robot: Annotated[
        Path | None,
        typer.Option("--robot", help="Robot whose limits to plan within.", show_default=_SHOWN % "hexapod/robot.toml"),
    ] = None,
    plans: Annotated[int, typer.Option(min=10, max=1_000_000, help="Plans of each kind of move.")] = 500,
    seed: Annotated[int, typer.Option(help="Seed of the random states.")] = 0,
) -> None:
    """The move generator beside Ruckig alone: plan time and move duration for the same random states."""
    robot = robot or shipped("hexapod/robot.toml")
    from motionkit.bench.moves import move_rows, render_moves
    from motionkit.profiles import load_robot

    with bad_input_exits():
        limits = load_robot(robot).limits()
    typer.echo(f"planning {plans} moves of each kind for {robot} ({limits.joints} joints)...", err=True)
    rows = move_rows(limits, plans, seed)
    typer.echo(render_moves(rows, limits.joints))
    finish(all(r.passed for r in rows))


@bench_app.command("compose")
def bench_compose(
    repeat: Annotated[int, typer.Option(min=1, max=10_000, help="Runs of the proof; the median is shown.")] = 20,
) -> None:
    """Five layers on the 18-joint tripod: composed into one exact curve and proven (target <= 50 ms),
    and one loop cycle's evaluation of it (target <= 50 us), beside the base alone and beside the six
    curves evaluated apart and summed."""
    from motionkit.bench.compose import compose_rows, render_compose

    typer.echo("composing and proving five layers on the tripod...", err=True)
    rows = compose_rows(repeat)
    typer.echo(render_compose(rows))
    finish(all(r.met is not False for r in rows))


@bench_app.command("ik")
def bench_ik(
    points: Annotated[int, typer.Option(min=1, max=100_000, help="Reachable random points a chain.")] = 200,
    seed: Annotated[int, typer.Option(help="Seed of the points and of the starts.")] = 1,
) -> None:
    """Inverse kinematics of reachable random points, each solved alone from a random start, on the
    shipped arm and a humanoid leg, beside ikpy on the same points from the same starts (targets:
    >= 99.5 % within 0.1 mm, median time <= 0.2 x ikpy's)."""
    from motionkit.bench.ik import ik_rows, render_ik

    typer.echo(
        f"solving {points} points on each chain, with motionkit and each reference installed (ikpy, PlaCo)...", err=True
    )
    rows = ik_rows(points, seed)
    typer.echo(render_ik(rows))
    finish(all(r.met is not False for r in rows))


@bench_app.command("retime")
def bench_retime(
    motions: Annotated[int, typer.Option(min=1, max=1000, help="Random motions to retime.")] = 30,
    seed: Annotated[int, typer.Option(help="Seed of the first random motion.")] = 1,
    robot: Annotated[
        Path | None,
        typer.Option(
            "--robot", help="Robot whose limits the long motion keeps.", show_default=_SHOWN % "hexapod/robot.toml"
        ),
    ] = None,
) -> None:
    """fit_to_limits beside uniform scaling, the lower bound and TOPP-RA's optimum of the same
    path (with toppra installed), on the same random motions; and one retiming of 60 keyframes
    x 18 joints, timed."""
    robot = robot or shipped("hexapod/robot.toml")
    from motionkit.bench.retime import TIME_TARGET_S, render_retime, retime_met, retime_rows, time_big
    from motionkit.profiles import load_robot

    typer.echo(f"retiming {motions} random motions (5-11 keyframes, 2-6 joints, clamped)...", err=True)
    rows = retime_rows(motions, seed)
    typer.echo(render_retime(rows))
    with bad_input_exits():
        limits = load_robot(robot).limits()
    ours, reference, duration = time_big(limits)
    fast = ours <= TIME_TARGET_S
    typer.echo(
        f"60 keyframes x {limits.joints} joints ({robot}'s limits): retimed to {duration:.3f} s "
        f"in {ours * 1e3:.0f} ms, {ours / reference:.1f} x the exact check of the result ({reference * 1e3:.0f} ms); "
        f"target <= {TIME_TARGET_S * 1e3:.0f} ms: {verdict(fast)}"
    )
    finish(retime_met(rows) and fast)


@bench_app.command("preview")
def bench_preview(
    motion: Annotated[
        Path | None, typer.Argument(help="The motion to render.", show_default=_SHOWN % "hexapod/walk.toml")
    ] = None,
    fps: Annotated[float, typer.Option(parser=Number(1, 120, "frames/s"), help="Frames a second.")] = 30.0,
) -> None:
    """How long `motionkit preview` takes to render a motion (GIF, and MP4 with the video extra),
    beside matplotlib's FuncAnimation + PillowWriter drawing the same figure, in the same run."""
    motion = motion or shipped("hexapod/walk.toml")
    from motionkit.bench.preview import REAL_TIME_TARGET, preview_met, preview_rows, render_preview

    loaded = load(motion)
    typer.echo(f"rendering {motion} three ways at {fps:g} fps...", err=True)
    with bad_input_exits():
        rows = preview_rows(loaded, fps)
    typer.echo(render_preview(rows, loaded))
    met = preview_met(rows, loaded)
    typer.echo(f"target: our GIF in <= {REAL_TIME_TARGET:g} x the motion's duration: {verdict(met)}")
    finish(met)


@bench_app.command("live")
def bench_live(
    seconds: Annotated[
        float, typer.Option(parser=Number(1, 3600, "s"), help="Seconds the script's thread is busy (or idle).")
    ] = 10.0,
    rate: Annotated[float, typer.Option(parser=Number(1, 10_000, "Hz"), help="The loop's rate, Hz.")] = 200.0,
    scenarios: Annotated[
        bool, typer.Option(help="Also the faults: a replace while fast, a burst, a stall, a choke.")
    ] = True,
    soak: Annotated[
        float, typer.Option(parser=Number(0, 86_400, "s"), help="Then a soak this long: memory over time (0: none).")
    ] = 0.0,
) -> None:
    """The live robot's loop (tripod, emulated hexapod) with the script idle, with its thread
    spinning, sending 1,000 commands a second, and the same player in a thread of the script
    beside it; then the fault scenarios on an emulated pan-tilt, and a soak if asked."""
    from motionkit.bench.live import (
        TRIPOD,
        in_thread_row,
        live_row,
        render_live,
        render_scenarios,
        scenario_rows,
        soak_row,
    )

    typer.echo(f"four runs of {seconds:g} s at {rate:g} Hz on the emulated hexapod...", err=True)
    rows = [
        live_row(TRIPOD, busy=False, seconds=seconds, rate_hz=rate),
        live_row(TRIPOD, busy=True, seconds=seconds, rate_hz=rate),
        live_row(TRIPOD, busy="commands", seconds=seconds, rate_hz=rate),
        in_thread_row(TRIPOD, seconds=seconds, rate_hz=rate),
    ]
    typer.echo(render_live(rows))
    typer.echo(
        "timing is each tick's start after its deadline over the whole run (the first second, the blend in, "
        "included); work is each cycle's own, from its start to its sleep; the live robot's loop runs in a "
        "process of its own and plans the script's commands beside its cycle"
    )
    if scenarios:
        typer.echo("the fault scenarios, on an emulated pan-tilt at 100 Hz...", err=True)
        typer.echo(render_scenarios(scenario_rows()))
        typer.echo(
            "a 2 s linear move, 0.8 s in: late is when it ended against its own time (the stall's should be about "
            "its 0.3 s); worst a is the largest acceleration its goals imply between gaps, of the limit (at most "
            "100 %); the choke ends in a fault that says the host cannot keep the rate; the tracker follows a point "
            "moving at half the velocity limit through stalls of 20-300 ms, and behind is how far its commanded pose "
            "trailed the point (the worst, right after a stall)"
        )
    if soak > 0:
        typer.echo(f"a soak of {soak:g} s: the tripod forever and a target every 20 ms...", err=True)
        row = soak_row(soak)
        met = max(row.loop_mb_per_hour, row.script_mb_per_hour) <= 1.0
        typer.echo(
            f"soak {row.seconds:.0f} s: loop {row.loop_mb:.1f} MB ({row.loop_mb_per_hour:+.2f} MB/h), "
            f"script {row.script_mb:.1f} MB ({row.script_mb_per_hour:+.2f} MB/h) over the second half; "
            f"target <= 1 MB/h: {verdict(met)}"
        )


@bench_app.command("emulator")
def bench_emulator(
    reads: Annotated[int, typer.Option(min=10, max=1_000_000, help="Back-to-back reads of the moving servo.")] = 2000,
    quiet_s: Annotated[
        float, typer.Option(parser=Number(0, 60, "s"), help="Seconds of silence before each read after quiet.")
    ] = 0.5,
) -> None:
    """How promptly the emulator answers the real SDK: polled back to back, after quiet spells,
    and a fast sync read of 18 servos, beside the wire time of the same exchanges."""
    from motionkit.bench.emulator import latency_rows, render_latency

    typer.echo("three workloads, each on a fresh emulated hexapod...", err=True)
    typer.echo(render_latency(latency_rows(reads=reads, quiet_s=quiet_s)))


@bench_app.command("play")
def bench_play(
    motion: Annotated[
        Path | None, typer.Option(help="A looping motion to play.", show_default=_SHOWN % "hexapod/tripod.toml")
    ] = None,
    seconds: Annotated[
        float, typer.Option(parser=Number(0.5, 3600, "s"), help="Seconds at each rate of the table.")
    ] = 10.0,
    rate: Annotated[list[float] | None, typer.Option(parser=RATE, help="Rates of the table, Hz (repeatable).")] = None,
    target_seconds: Annotated[
        float, typer.Option(parser=SECONDS, help="Seconds of the 200 Hz target run (0: skip it).")
    ] = 60.0,
    trial_seconds: Annotated[
        float, typer.Option(parser=SECONDS, help="Seconds of each trial of the highest-rate search (0: skip it).")
    ] = 5.0,
) -> None:
    """The player's tick lateness (jitter) and missed deadlines: at each rate on the emulated
    chain and on SimBus, beside the clock alone (the machine's floor, measured in the same run);
    the 200 Hz targets over a minute; and the highest rate kept, beside the bus's ceiling."""
    motion = motion or shipped("hexapod/tripod.toml")
    from motionkit.errors import BenchError

    rates = tuple(rate or (100.0, 200.0, 500.0))
    loaded = load(motion)
    if not loaded.curve().periodic:
        bad_input(f"{motion}: bench play needs a looping motion")
    try:
        met = _bench_play(loaded, rates, seconds, target_seconds, trial_seconds)
    except BenchError as err:
        say(f"benchmark run failed: {err}")
        raise typer.Exit(EXIT_LIMIT) from None
    finish(met)


def _bench_play(
    loaded: AnyMotion, rates: tuple[float, ...], seconds: float, target_seconds: float, trials: float
) -> bool:
    """The benchmark's output; whether every target it ran was met."""
    from motionkit.bench.play import (
        clock_alone,
        emulated_chain,
        emulated_row,
        flat_out_cycle_s,
        play_rows,
        render_flat_out,
        render_play,
        render_sustained,
        render_target,
        sustained_met,
        sustained_rate,
        target_met,
    )
    from motionkit.bus.dynamixel.protocol import ceiling_s

    met = True

    with bad_input_exits():
        typer.echo(f"the table: {len(rates)} rates x 3 loops x {seconds:g} s ...", err=True)
        rows = play_rows(loaded, rates, seconds)
        typer.echo(render_play(rows))
        typer.echo(
            "(lateness of each tick's start after its deadline; a tick a period late is missed, and the loop "
            "skips ahead: 'skips' counts those events, one long pause being one skip of many deadlines. "
            "read 1/k: the servos are read every k-th cycle, as `motionkit play` would; stolen: the share of "
            "CPU time the hypervisor kept from this virtual machine during the run, where Linux tells it)"
        )
        if target_seconds > 0:
            typer.echo(f"\nthe 200 Hz target run: 2 x {target_seconds:g} s ...", err=True)
            target = [clock_alone(200.0, target_seconds), emulated_row(loaded, 200.0, target_seconds)]
            typer.echo(render_play(target))
            typer.echo(render_target(*target))
            met = target_met(target[1])
        if trials > 0:
            ceiling = 1 / ceiling_s(len(loaded.joints), loaded.robot.baud, 4)  # positions, as the player reads
            typer.echo("\nthe highest-rate search ...", err=True)
            with emulated_chain(loaded) as chain:  # one chain for the flat-out run and every trial
                cycle = flat_out_cycle_s(loaded, ceiling, trials, chain)
                typer.echo(render_flat_out(cycle, ceiling))
                searched = sustained_rate(
                    loaded, ceiling, trials, chain, flat_out_hz=1 / cycle if cycle > 0 else math.inf
                )
            typer.echo(render_sustained(searched, ceiling))
            met = met and sustained_met(searched, ceiling)
        if trials > 0 and len(loaded.robot.buses) == 1:
            import tempfile

            from motionkit.bench.bus import SPLIT_TARGET, render_split, split_met, split_robot
            from motionkit.bench.play import split_play_rows

            typer.echo("\nthe player on two buses against one ...", err=True)
            with tempfile.TemporaryDirectory() as folder:
                table = split_play_rows(loaded, split_robot(loaded.robot, Path(folder)), trials)
            typer.echo(render_split(table))
            ok = split_met(table)
            typer.echo(f"the player on two buses, wire model: target >= {SPLIT_TARGET:g} x one bus: " + verdict(ok))
            met = met and ok
    return met
