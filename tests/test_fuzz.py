"""The fuzz suite: structured mutations of the shipped profiles, of RoboPlus .mtn pages and of
CSV keyframes, through the real loaders and the command line in this process.

The only outcomes allowed: a valid result (a motion that loads, a command that exits 0 or 1
with output that loads back), or an input error of one line and exit 2. An exception of any
other kind, a traceback, exit 70 (an internal error) or a case that runs away is a failure, and
hypothesis shrinks it to the smallest input that shows it. The corpus of the cases found by
hand is tests/data/hostile/ (tests/test_hostile.py).
"""

from __future__ import annotations

import copy
import os
import signal
import tomllib
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from motionkit.errors import InputError
from motionkit.profiles import load_motion
from motionkit.profiles.writer import string, value
from tests.clirun import run
from tests.paths import BIOLOID, PROFILES

CASE_BOUND_S = 60  # a case that runs longer is unbounded work, not a slow machine
SHIPPED = sorted(p for p in PROFILES.glob("*/*.toml") if p.name != "robot.toml")
ROBOTS = sorted(PROFILES.glob("*/robot.toml"))


class RanAway(BaseException):  # not an Exception: nothing in the command line may catch it
    """A case ran past CASE_BOUND_S."""


@contextmanager
def bounded() -> Iterator[None]:
    """Fail a case that runs away (an unbounded loop, a read that never ends)."""

    def ring(_signal: int, _frame: FrameType | None) -> None:
        raise RanAway(f"the case ran over {CASE_BOUND_S} s: some input is not bounded")

    previous = signal.signal(signal.SIGALRM, ring)
    signal.alarm(CASE_BOUND_S)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


# ------------------------------------------------------------------ hostile values
hostile_numbers = st.one_of(
    st.sampled_from([0, -1, 1, 2**63, -(2**63), 10**400, 1e308, -1e308, 5e-324, 1e-300, 1e9, -1e9]),
    st.sampled_from([float("nan"), float("inf"), float("-inf")]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(),
)
hostile_text = st.one_of(
    st.sampled_from(["", " ", "robot.toml", "../robot.toml", "natural", "quintic", "kochanek-bartels", "\x00", "\x7f"]),
    st.text(alphabet=st.characters(codec="utf-8"), max_size=12),  # control characters, emoji, right-to-left
)


def nested(depth: int) -> object:
    item: object = 1.0
    for _ in range(depth):
        item = [item]
    return item


hostile_values = st.one_of(
    hostile_numbers,
    hostile_text,
    st.booleans(),
    st.just([]),
    st.just({}),
    st.integers(2, 40).map(nested),
    st.lists(hostile_numbers, max_size=5),
    st.dictionaries(hostile_text, hostile_numbers, max_size=3),
)


def paths(document: object, prefix: tuple[Any, ...] = ()) -> Iterator[tuple[Any, ...]]:
    """Every place in a parsed document (keys of tables, indices of arrays)."""
    if isinstance(document, dict):
        for key, item in document.items():
            yield (*prefix, key)
            yield from paths(item, (*prefix, key))
    elif isinstance(document, list):
        for index, item in enumerate(document):
            yield (*prefix, index)
            yield from paths(item, (*prefix, index))


def leaf(document: dict[str, Any], place: tuple[Any, ...]) -> object:
    item: Any = document
    for step in place:
        item = item[step]
    return item


@st.composite
def mutated(draw: st.DrawFn, document: dict[str, Any]) -> dict[str, Any]:
    """``document`` with one to three changes: mostly a number made hostile (so most cases
    get past the structure to the maths), else any value replaced, a key deleted or an
    unknown key added."""
    result = copy.deepcopy(document)
    for _ in range(draw(st.integers(1, 3))):
        places = list(paths(result))
        numbers = [
            p for p in places if isinstance(leaf(result, p), int | float) and not isinstance(leaf(result, p), bool)
        ]
        action = draw(st.sampled_from(["number"] * 6 + ["replace"] * 2 + ["delete", "add"]))
        if action == "number" and numbers:
            places = numbers
        if not places:
            break
        *head, last = draw(st.sampled_from(places))
        parent: Any = leaf(result, tuple(head))
        if action == "number":
            parent[last] = draw(hostile_numbers)
        elif action == "delete":
            del parent[last]
        elif action == "add" and isinstance(parent, dict):
            parent[draw(hostile_text)] = draw(hostile_values)
        else:
            parent[last] = draw(hostile_values)
    return result


def to_toml(document: dict[str, Any]) -> str:
    """A parsed document as TOML again: top-level values, then tables, then arrays of tables."""

    def key(name: str) -> str:
        return name if name and all((c.isalnum() and c.isascii()) or c in "_-" for c in name) else string(name)

    lines: list[str] = []
    tables = {k: v for k, v in document.items() if isinstance(v, dict)}
    arrays = {k: v for k, v in document.items() if isinstance(v, list) and v and all(isinstance(t, dict) for t in v)}
    for name, item in document.items():
        if name not in tables and name not in arrays:
            lines.append(f"{key(name)} = {value(item)}")
    for name, table in tables.items():
        lines += [f"[{key(name)}]", *(f"{key(k)} = {value(v)}" for k, v in table.items())]
    for name, array in arrays.items():
        for table in array:
            lines += [f"[[{key(name)}]]", *(f"{key(k)} = {value(v)}" for k, v in table.items())]
    return "\n".join(lines) + "\n"


def copy_into(folder: Path, source: Path) -> None:
    (folder / source.name).write_bytes(source.read_bytes())


def assert_one_line_exit_2(code: int, err: str) -> None:
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("motionkit: "), (code, err)


def assert_fine_or_refused(code: int, err: str) -> None:
    """Exit 0 or 1 (a limit broken) is a result; 2 must be one line; anything else is a bug."""
    assert code in (0, 1, 2), (code, err)
    assert "Traceback" not in err and "internal error" not in err, err
    if code == 2:
        assert_one_line_exit_2(code, err)


# 40 cases a test in every run; MOTIONKIT_FUZZ_EXAMPLES=2000 for a long hunt
FUZZ = settings(
    max_examples=int(os.environ.get("MOTIONKIT_FUZZ_EXAMPLES", "40")),
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


# ------------------------------------------------------------------- motion files
@FUZZ
@given(data=st.data(), source=st.sampled_from(SHIPPED))
def test_a_mutated_shipped_motion_loads_or_is_one_input_error_and_every_command_agrees(
    tmp_path_factory: pytest.TempPathFactory, capsys: pytest.CaptureFixture[str], data: st.DataObject, source: Path
) -> None:
    folder = tmp_path_factory.mktemp("motion")
    original = tomllib.loads(source.read_text(encoding="utf-8"))
    beside = ["robot.toml", *(part["motion"] for part in original.get("sequence", []))]  # and a sequence's parts
    for name in beside:
        copy_into(folder, source.parent / name)
    path = folder / source.name
    path.write_text(to_toml(data.draw(mutated(original))), encoding="utf-8")
    with bounded():
        try:
            load_motion(path)
            loaded = True
        except InputError as err:
            assert "\n" not in str(err), str(err)
            loaded = False
        code, _, err = run(capsys, "check", str(path))
        assert_fine_or_refused(code, err)
        assert (code != 2) == loaded, err
        if not loaded:
            return
        out = folder / "out.csv"
        code, _, err = run(capsys, "export", str(path), "--rate", "20", "-o", str(out))
        assert_fine_or_refused(code, err)
        if code == 0:
            assert "nan" not in out.read_text(encoding="utf-8") and "inf" not in out.read_text(encoding="utf-8")
        retimed = folder / "retimed.toml"
        code, _, err = run(capsys, "retime", str(path), "-o", str(retimed))
        assert_fine_or_refused(code, err)
        if code == 0:
            load_motion(retimed)  # exit 0: what was written loads


@FUZZ
@given(data=st.data(), source=st.sampled_from(ROBOTS))
def test_a_mutated_shipped_robot_loads_or_is_one_input_error(
    tmp_path_factory: pytest.TempPathFactory, capsys: pytest.CaptureFixture[str], data: st.DataObject, source: Path
) -> None:
    folder = tmp_path_factory.mktemp("robot")
    motion = next(p for p in SHIPPED if p.parent == source.parent and "sequence" not in p.read_text(encoding="utf-8"))
    copy_into(folder, motion)
    robot = tomllib.loads(source.read_text(encoding="utf-8"))
    (folder / "robot.toml").write_text(to_toml(data.draw(mutated(robot))), encoding="utf-8")
    with bounded():
        for args in (["info", str(folder / "robot.toml")], ["check", str(folder / motion.name)]):
            code, _, err = run(capsys, *args)
            assert_fine_or_refused(code, err)


# ------------------------------------------------------------------ RoboPlus pages
FLAGS = " ".join(["0"] + ["1"] * 18 + ["0"] * 7)
POSE = " ".join(["512"] * 26)
MOVED = " ".join(["512", "600", *(["512"] * 24)])
MTN_LINES = [
    "type=motion",
    "version=1.01",
    f"enable={FLAGS}",
    "motor_type=" + " ".join(["0"] * 26),
    "page_begin",
    "name=wave",
    "compliance=" + " ".join(["5"] * 26),
    "play_param=2 0 2 1.0 32",
    f"step={POSE} 0.000 0.500",
    f"step={MOVED} 0.200 0.800",
    "page_end",
    "page_begin",
    "name=back",
    "compliance=" + " ".join(["5"] * 26),
    "play_param=0 0 1 1.5 32",
    f"step={MOVED} 0.000 0.400",
    f"step={POSE} 0.100 0.600",
    "page_end",
]
hostile_tokens = st.one_of(
    st.sampled_from(["nan", "inf", "-inf", "-1", "0", "1e9", "1000000000", "99999999999999999999", "", "x", "0x10"]),
    st.sampled_from(["4096", "65535", "-512", "0.0000001", "1e-300", "1e308"]),
    hostile_text.filter(lambda t: "\n" not in t and "\r" not in t),
)


@st.composite
def mutated_mtn(draw: st.DrawFn) -> str:
    lines = list(MTN_LINES)
    for _ in range(draw(st.integers(1, 4))):
        index = draw(st.integers(0, len(lines) - 1))
        action = draw(st.sampled_from(["token", "token", "token", "drop", "repeat"]))
        if action == "drop":
            del lines[index]
        elif action == "repeat":
            lines.insert(index, lines[index])
        else:
            key, _, rest = lines[index].partition("=")
            tokens = rest.split() or [""]
            tokens[draw(st.integers(0, len(tokens) - 1))] = draw(hostile_tokens)
            lines[index] = f"{key}={' '.join(tokens)}" if "=" in lines[index] else " ".join(tokens)
    return "\n".join(lines) + "\n"


@FUZZ
@given(text=mutated_mtn())
def test_a_mutated_mtn_file_imports_motions_that_load_or_is_one_input_error(
    tmp_path_factory: pytest.TempPathFactory, capsys: pytest.CaptureFixture[str], text: str
) -> None:
    folder = tmp_path_factory.mktemp("mtn")
    source = folder / "motion.mtn"
    source.write_text(text, encoding="utf-8")
    out = folder / "out"
    with bounded():
        code, stdout, err = run(capsys, "import", "mtn", str(source), "--robot", str(BIOLOID), "--out", str(out))
    if code == 2:
        assert_one_line_exit_2(code, err.splitlines()[-1] if err else err)
        return
    assert code == 0, err
    assert "Traceback" not in err and "internal error" not in err
    written = sorted(out.glob("*.toml"))
    assert written, stdout
    for path in written:  # exit 0: every file written loads
        load_motion(path)


# ------------------------------------------------------------------------ CSV files
CSV_ROWS = [["t_s", "pan_deg", "tilt_deg"], ["0", "0", "0"], ["0.5", "20", "5"], ["1", "40", "-10"], ["2", "0", "0"]]


@st.composite
def mutated_csv(draw: st.DrawFn) -> str:
    rows = [list(r) for r in CSV_ROWS]
    for _ in range(draw(st.integers(1, 4))):
        row = draw(st.integers(0, len(rows) - 1))
        action = draw(st.sampled_from(["cell", "cell", "cell", "drop-row", "drop-cell", "add-cell"]))
        if action == "drop-row":
            del rows[row]
        elif action == "drop-cell" and rows[row]:
            del rows[row][draw(st.integers(0, len(rows[row]) - 1))]
        elif action == "add-cell":
            rows[row].append(draw(hostile_tokens))
        elif rows[row]:
            rows[row][draw(st.integers(0, len(rows[row]) - 1))] = draw(hostile_tokens)
    return "\n".join(",".join(cell.replace(",", ";").replace('"', "'") for cell in r) for r in rows) + "\n"


@FUZZ
@given(text=mutated_csv(), periodic=st.booleans())
def test_a_mutated_csv_imports_a_motion_that_loads_or_is_one_input_error(
    tmp_path_factory: pytest.TempPathFactory, capsys: pytest.CaptureFixture[str], text: str, periodic: bool
) -> None:
    folder = tmp_path_factory.mktemp("csv")
    source = folder / "keys.csv"
    source.write_text(text, encoding="utf-8")
    out = folder / "keys.toml"
    robot = PROFILES / "pan-tilt" / "robot.toml"
    period = ["--period", "3"] if periodic else []
    with bounded():
        code, _, err = run(capsys, "import", "csv", str(source), "--robot", str(robot), "-o", str(out), *period)
    if code == 2:
        assert_one_line_exit_2(code, err)
        assert not out.exists()
        return
    assert code == 0, err
    load_motion(out)
