"""The command line's frame: the app and its groups, exit codes, option parsers, the one-line
error, and the entry point that maps every way a command can end to an exit code.

Commands import what they need when they run, so ``motionkit --help`` stays quick.
Exit codes: 0 fine, 1 limits violated (or a benchmark target missed), 2 bad input.
"""

from __future__ import annotations

import inspect
import math
import re
import sys
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, NoReturn

import typer

if TYPE_CHECKING:
    from motionkit.profiles import AnyMotion

app = typer.Typer(
    no_args_is_help=True,
    add_completion=False,
    rich_markup_mode=None,  # help is plain text: a [timing] in it is a word, not markup
    help="Servo motion profiles: keyframes to smooth, limit-proven setpoint streams.",
)
bench_app = typer.Typer(no_args_is_help=True, help="Benchmarks, each against a reference measured in the same run.")
app.add_typer(bench_app, name="bench")
import_app = typer.Typer(no_args_is_help=True, help="Import motions from other formats into motion files.")
app.add_typer(import_app, name="import")

MotionArg = Annotated[Path, typer.Argument(help="A motion file (profiles/<robot>/<motion>.toml).", show_default=False)]


# 0 done; 1 a limit broken, a target missed, the servos failed; 2 bad input; 70 a bug (EX_SOFTWARE,
# sysexits.h); 130 interrupted; 128 + N ended by signal N (the shell's convention)
EXIT_OK, EXIT_LIMIT, EXIT_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED, EXIT_SIGNALLED = 0, 1, 2, 70, 130, 128


def finish(ok: bool) -> NoReturn:
    """End a command: exit 0 when ``ok`` (every limit kept, every target met), else 1."""
    raise typer.Exit(EXIT_OK if ok else EXIT_LIMIT)


class Number:
    """An option's number (a typer ``parser``): finite, within ``low..high`` (``low`` itself
    excluded when ``above``), in ``unit``; anything else is refused with the range it may take."""

    def __init__(self, low: float, high: float, unit: str = "", above: bool = False) -> None:
        self.low, self.high, self.unit, self.above = low, high, unit, above
        # the metavar help shows (click names a parser by its __name__): <s>, <Hz>, <number>
        self.__name__ = {"": "number", "s": "seconds"}.get(unit, unit)

    def allowed(self) -> str:
        """The range in words, e.g. '0 < x <= 10000 Hz'."""
        unit = f" {self.unit}" if self.unit else ""
        return f"{self.low:g} {'<' if self.above else '<='} x <= {self.high:g}{unit}"

    def __call__(self, value: str | float) -> float:
        """``value`` as a float in range; typer.BadParameter naming the range otherwise."""
        try:
            number = float(value)
        except ValueError:
            raise typer.BadParameter(f"{str(value)[:40]!r} is not a number") from None
        inside = (self.low < number if self.above else self.low <= number) and number <= self.high
        if not (math.isfinite(number) and inside):
            raise typer.BadParameter(f"{number:g} is outside {self.allowed()}")
        return number


RATE = Number(0, 10_000, "Hz", above=True)  # setpoints or samples a second
SECONDS = Number(0, 3600, "s")
FRACTION = Number(0, 1)


_LONGEST = 600  # characters of a message, at most


def say(message: object) -> None:
    """One line on stderr, ``motionkit: message``: control characters (a newline in a file's
    name, say) are escaped, so a message is always one line."""
    text = "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(message))
    if len(text) > _LONGEST:  # a key or a name of a megabyte stays a readable line
        text = f"{text[: _LONGEST // 2]} ... {text[-_LONGEST // 2 :]}"
    typer.echo(f"motionkit: {text}", err=True)


@contextmanager
def bad_input_exits() -> Iterator[None]:
    """Errors in files and arguments: one line on stderr, exit code 2, no traceback."""
    from motionkit.errors import InputError, PlotUnavailable

    try:
        yield
    except (InputError, PlotUnavailable, OSError) as err:
        say(err)
        raise typer.Exit(EXIT_INPUT) from None


def load(path: Path) -> AnyMotion:
    from motionkit.profiles import load_motion

    with bad_input_exits():
        return load_motion(path)


def _version(value: bool) -> None:
    if value:
        from motionkit import __version__

        typer.echo(f"motionkit {__version__}")
        raise typer.Exit()


_DEBUG = False  # --debug: an internal error shows its traceback


@app.callback()
def _main(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Print the version and exit.")
    ] = False,
    debug: Annotated[bool, typer.Option("--debug", help="Show the traceback of an internal error.")] = False,
) -> None:
    """motionkit: joint-angle keyframes to smooth, timed, limit-proven setpoints.

    Exit codes: 0 done; 1 a limit is broken, or the servos failed (a fault, no answer); 2 a bad
    file or option (one line says which); 70 an internal error (a bug: please report it, with the
    traceback from --debug); 130 interrupted.
    """
    global _DEBUG
    _DEBUG = debug


def outputs(*paths: Path | None) -> None:
    """Every output the command will write, checked now that its inputs are read: a regular
    file (or none yet) in a folder that exists, and none of the files it read (exit 2)."""
    from motionkit.files import output_target

    with bad_input_exits():
        for path in paths:
            if path is not None:
                output_target(path)


def bad_input(message: str) -> NoReturn:
    say(message)
    raise typer.Exit(EXIT_INPUT)


def unwrap_help(typer_app: typer.Typer) -> None:
    """Every command's help from its docstring, each paragraph one line (the terminal wraps it):
    a docstring is wrapped for the source, and help would keep its line breaks mid-sentence.
    Lines that start a list item (``- ``) keep theirs. The list of commands shows each one's
    first clause whole."""
    for info in typer_app.registered_commands:
        if info.help is None and info.callback is not None and info.callback.__doc__:
            paragraphs = inspect.cleandoc(info.callback.__doc__).split("\n\n")
            info.help = "\n\n".join(re.sub(r"\n(?!- )", " ", p) for p in paragraphs)
            if info.short_help is None:  # the list of commands: the first clause, whole
                info.short_help = re.split(r"[.:;] ", info.help.split("\n\n")[0], maxsplit=1)[0].rstrip(".")
    for group in typer_app.registered_groups:
        if group.typer_instance is not None:
            unwrap_help(group.typer_instance)


def main() -> None:
    """Console entry point: every way a command can end, as one line and an exit code."""
    from motionkit.errors import InputError, MotionkitError, PlotUnavailable

    try:
        from motionkit.files import guarding_inputs

        # numpy's floating-point warnings are bugs: one line, exit 70; an output may not
        # overwrite a file the command reads
        with warnings.catch_warnings(), guarding_inputs():
            warnings.simplefilter("error", RuntimeWarning)
            code = app(standalone_mode=False, prog_name="motionkit")
    except typer.Abort:  # Ctrl-C while typer read or parsed
        sys.exit(EXIT_INTERRUPTED)
    except typer.TyperException as err:  # an option or argument the command line cannot take
        message, context = err.format_message(), getattr(err, "ctx", None)
        if message:  # none: the command's help, asked for by giving it nothing, is printed already
            command = context.command_path if context is not None else "motionkit"
            say(f"{message} (see {command} --help)")
        sys.exit(EXIT_INPUT)
    except (InputError, PlotUnavailable) as err:  # anything the commands did not phrase themselves
        say(err)
        sys.exit(EXIT_INPUT)
    except MotionkitError as err:
        say(err)
        sys.exit(EXIT_LIMIT)
    except KeyboardInterrupt:
        sys.exit(EXIT_INTERRUPTED)
    except Exception as err:  # a bug: say so in one line, not as the user's mistake
        if _DEBUG:
            raise
        typer.echo(
            f"motionkit: internal error: {type(err).__name__}: {err} "
            "(motionkit --debug COMMAND ... shows the traceback)",
            err=True,
        )
        sys.exit(EXIT_INTERNAL)
    sys.exit(code if isinstance(code, int) else 0)
