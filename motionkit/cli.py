"""The ``motionkit`` command line.

Commands import what they need when they run, so ``motionkit --help`` stays quick.
Exit codes: 0 fine, 1 limits violated (or a benchmark target missed), 2 bad input.
"""

from __future__ import annotations

import json
import math
import sys
from typing import Annotated

import typer

app = typer.Typer(
    no_args_is_help=True,
    add_completion=False,
    help="Servo motion profiles: keyframes to smooth, limit-proven setpoint streams.",
)
bench_app = typer.Typer(
    no_args_is_help=True, help="Benchmarks, each against a reference measured in the same run."
)
app.add_typer(bench_app, name="bench")


def _version(value: bool) -> None:
    if value:
        from motionkit import __version__

        typer.echo(f"motionkit {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
) -> None:
    """motionkit: joint-angle keyframes to smooth, timed, limit-proven setpoints."""


@app.command()
def methods() -> None:
    """List the interpolation methods, their options and whether they pass through keyframes."""
    from motionkit.families import INTERPOLATING, METHODS, method_options

    for name in METHODS:
        options = ", ".join(f"{k}{' (required)' if req else ''}" for k, req in method_options(name).items())
        kind = "interpolating" if name in INTERPOLATING else "approximating"
        typer.echo(f"{name:24} {kind:14} options: {options or 'none'}")


@app.command()
def demo(
    rate: Annotated[float, typer.Option(help="Stream rate for the streaming step, Hz.")] = 200.0,
    loops: Annotated[int, typer.Option(min=1, help="Gait loops to stream.")] = 3,
) -> None:
    """Tour the engine on a built-in 18-servo hexapod tripod gait: every family's continuity
    and exact limit check, a retime onto the limits, and a setpoint stream."""
    from motionkit.demo import run_demo

    if not (math.isfinite(rate) and rate > 0):
        _bad_input(f"--rate must be a positive number of Hz, got {rate}")
    raise typer.Exit(run_demo(rate_hz=rate, loops=loops, echo=typer.echo))


@bench_app.command("engine")
def bench_engine(
    repeat: Annotated[int, typer.Option(min=1, help="Timed runs per workload (the median is reported).")] = 7,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print one JSON object instead of a table.")
    ] = False,
) -> None:
    """Fit and sample a 60 s, 18-joint periodic gait; stream it; check 1,000 segments exactly."""
    from motionkit.bench import engine_rows, render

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
    raise typer.Exit(1 if any(r.passed is False for r in rows) else 0)


def _bad_input(message: str) -> None:
    typer.echo(f"motionkit: {message}", err=True)
    raise typer.Exit(2)


def main() -> None:
    """Console entry point."""
    from motionkit.errors import MotionkitError

    try:
        app()
    except MotionkitError as err:  # anything the commands did not phrase themselves
        typer.echo(f"motionkit: {err}", err=True)
        sys.exit(2)
