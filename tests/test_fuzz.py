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
from tests.paths import BIOLOID, PROFILES, copy_files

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
    copy_files(folder, source.parent, source.name)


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


# ------------------------------------------------ outputs that name inputs, and links
PAN_TILT_FILES = ("robot.toml", "scan.toml", "pan-tilt.urdf")
# each command with the output option it is given (the other outputs, if any, are fresh names)
WRITERS = {
    "retime -o": lambda m, out, fresh: ["retime", m, "-o", out],
    "retime --plot": lambda m, out, fresh: ["retime", m, "-o", fresh + ".toml", "--plot", out],
    "export -o": lambda m, out, fresh: ["export", m, "--rate", "20", "-o", out],
    "plot -o": lambda m, out, fresh: ["plot", m, "-o", out],
    "play --log": lambda m, out, fresh: ["play", m, "--loops", "1", "--log", out],
    "simulate --plot": lambda m, out, fresh: ["simulate", m, "--loops", "1", "--plot", out],
}


def pan_tilt_in(folder: Path) -> dict[str, bytes]:
    """The pan-tilt's robot, scan and URDF in ``folder``; their bytes by name."""
    copy_files(folder, PROFILES / "pan-tilt", *PAN_TILT_FILES)
    return {name: (folder / name).read_bytes() for name in PAN_TILT_FILES}


def another_name(folder: Path, victim: Path, how: str, hops: int) -> str:
    """A path that is ``victim`` under another name: the same, through ``..``, a hard link, or
    a chain of ``hops`` symbolic links (relative or absolute)."""
    if how == "same":
        return str(victim)
    if how == "dotdot":
        (folder / "sub").mkdir(exist_ok=True)
        return str(folder / "sub" / ".." / victim.name)
    if how == "hardlink":
        os.link(victim, folder / f"hard{victim.suffix}")
        return str(folder / f"hard{victim.suffix}")
    target: Path = victim
    for k in range(hops):
        link = folder / f"link{k}{victim.suffix}"
        link.symlink_to(target.name if how == "relative link" else target)
        target = link
    return str(target)


@FUZZ
@given(
    command=st.sampled_from(sorted(WRITERS)),
    victim=st.sampled_from(["robot.toml", "scan.toml"]),
    how=st.sampled_from(["same", "dotdot", "hardlink", "relative link", "absolute link"]),
    hops=st.integers(1, 4),
)
def test_an_output_naming_an_input_in_any_way_is_refused_and_nothing_changes(
    tmp_path_factory: pytest.TempPathFactory,
    capsys: pytest.CaptureFixture[str],
    command: str,
    victim: str,
    how: str,
    hops: int,
) -> None:
    folder = tmp_path_factory.mktemp("overwrite")
    before = pan_tilt_in(folder)
    out = another_name(folder, folder / victim, how, hops)
    names_before = {p.name for p in folder.iterdir()}
    with bounded():
        code, _, err = run(capsys, *WRITERS[command](str(folder / "scan.toml"), out, str(folder / "fresh")))
    assert_one_line_exit_2(code, err)
    if command in ("retime -o", "play --log"):  # a .toml is their kind of output: refused as an input
        assert "is a file this command reads" in err, err
    assert {name: (folder / name).read_bytes() for name in PAN_TILT_FILES} == before
    assert {p.name for p in folder.iterdir()} == names_before  # nothing new written


@FUZZ
@given(
    source=st.sampled_from(["chain", "dangling", "loop", "folder"]),
    hops=st.integers(1, 4),
    output=st.sampled_from(["plain", "link to a new file", "dangling into a missing folder", "loop", "folder"]),
)
def test_inputs_and_outputs_through_links_load_back_or_are_one_line(
    tmp_path_factory: pytest.TempPathFactory, capsys: pytest.CaptureFixture[str], source: str, hops: int, output: str
) -> None:
    """A motion reached through links reads its robot beside the real file; an output through a
    link is written where the link leads and loads back through the link; a link that leads
    nowhere, round in a loop or to a folder is one line."""
    real = tmp_path_factory.mktemp("real")
    pan_tilt_in(real)
    work = tmp_path_factory.mktemp("work")
    target = {
        "chain": real / "scan.toml",
        "dangling": real / "gone.toml",
        "loop": work / f"in{hops - 1}",
        "folder": real,
    }
    link = target[source]
    for k in range(hops):
        here = work / f"in{k}"
        here.symlink_to(link)
        link = here
    elsewhere = tmp_path_factory.mktemp("elsewhere")
    out = work / "out.toml"
    if output == "link to a new file":
        out.symlink_to(elsewhere / "new.toml")
    elif output == "dangling into a missing folder":
        out.symlink_to(elsewhere / "missing" / "new.toml")
    elif output == "loop":
        out.symlink_to(work / "out2.toml")
        (work / "out2.toml").symlink_to(out)
    elif output == "folder":
        out.symlink_to(elsewhere)
    with bounded():
        code, _, err = run(capsys, "retime", str(link), "-o", str(out))
    if source == "chain" and output in ("plain", "link to a new file"):
        assert code == 0, err
        load_motion(out)  # through the link, as it will be read
        return
    assert_one_line_exit_2(code, err)
    assert not (elsewhere / "new.toml").exists() and not (elsewhere / "missing").exists()


# ------------------------------------------------------------------ nested sequences
@st.composite
def sequence_graphs(draw: st.DrawFn) -> list[list[int] | None]:
    """Files 0..n-1: None is a motion (a leaf), a list the files a sequence names, in order
    (any file, itself and those that name it included: cycles happen)."""
    n = draw(st.integers(2, 7))
    files: list[list[int] | None] = [None if draw(st.booleans()) else [] for _ in range(n)]
    files[0] = files[0] if files[0] is not None else []
    for k, entry in enumerate(files):
        if entry is not None:
            entry += draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=4))
        files[k] = entry
    return files


def reaches_a_cycle(files: list[list[int] | None], start: int) -> bool:
    """Whether a chain of references from ``start`` comes back to a file already on it."""

    def walk(node: int, chain: tuple[int, ...]) -> bool:
        children = files[node] or []
        return any(child in chain or walk(child, (*chain, child)) for child in children)

    return walk(start, (start,))


@FUZZ
@given(files=sequence_graphs(), loops=st.integers(1, 4), transition=st.one_of(st.none(), st.floats(1e-3, 1e4)))
def test_sequences_of_sequences_in_any_shape_load_or_name_the_cycle_in_one_line(
    tmp_path_factory: pytest.TempPathFactory,
    capsys: pytest.CaptureFixture[str],
    files: list[list[int] | None],
    loops: int,
    transition: float | None,
) -> None:
    folder = tmp_path_factory.mktemp("nested")
    copy_into(folder, PROFILES / "pan-tilt" / "robot.toml")
    scan = (PROFILES / "pan-tilt" / "scan.toml").read_text(encoding="utf-8")
    for k, entry in enumerate(files):
        if entry is None:
            (folder / f"f{k}.toml").write_text(scan, encoding="utf-8")
            continue
        timing = "" if transition is None else f"transition_s = {transition!r}\n"
        parts = "".join(f'[[sequence]]\nmotion = "f{c}.toml"\nloops = {loops}\n{timing}\n' for c in entry)
        (folder / f"f{k}.toml").write_text(f'[motion]\nname = "f{k}"\nrobot = "robot.toml"\n\n{parts}')
    with bounded():
        code, _, err = run(capsys, "check", str(folder / "f0.toml"))
    assert_fine_or_refused(code, err)
    if reaches_a_cycle(files, 0):
        assert code == 2 and "the sequence refers to itself" in err, err
    else:
        assert code == 0 or "curve segments long" in err, err


# ---------------------------------------------------------------------- URDF numbers
urdf_numbers = st.one_of(
    st.sampled_from(["1e400", "-1e400", "nan", "inf", "-inf", "1e308", "-1e308", "5e-324", "1e-300", "0", "-0"]),
    st.sampled_from(["", "abc", "1,2", "0x10", "1" * 400, "1e6", "-1e6", "1e7"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
)


@FUZZ
@given(data=st.data())
def test_a_urdf_with_hostile_numbers_imports_and_previews_or_is_one_line(
    tmp_path_factory: pytest.TempPathFactory, capsys: pytest.CaptureFixture[str], data: st.DataObject
) -> None:
    import re

    folder = tmp_path_factory.mktemp("urdf")
    copy_files(folder, PROFILES / "arm", "robot.toml", "pick-and-place.toml")
    text = (PROFILES / "arm" / "arm.urdf").read_text(encoding="utf-8")
    numbers = list(re.finditer(r'(?:xyz|rpy|lower|upper|velocity|effort)="([^"]*)"', text))
    for _ in range(data.draw(st.integers(1, 3))):
        place = data.draw(st.sampled_from(numbers))
        fields = place.group(1).split() or [""]
        k = data.draw(st.integers(0, len(fields) - 1))
        fields[k] = data.draw(urdf_numbers)
        start, end = place.span(1)
        text = text[:start] + " ".join(fields) + text[end:]
        numbers = list(re.finditer(r'(?:xyz|rpy|lower|upper|velocity|effort)="([^"]*)"', text))
    (folder / "arm.urdf").write_text(text, encoding="utf-8")
    with bounded():
        out = folder / "imported.toml"
        args = ["--model", "XL330-M288", "--ids", "1,2,3,4,5,6"]
        code, _, err = run(capsys, "import", "urdf", str(folder / "arm.urdf"), "--out", str(out), *args)
        assert_fine_or_refused(code, err)
        assert (code == 0) == out.exists(), err
        code, _, err = run(capsys, "preview", str(folder / "pick-and-place.toml"), "-o", str(folder / "p.png"))
        assert_fine_or_refused(code, err)
