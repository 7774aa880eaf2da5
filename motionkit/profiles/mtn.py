"""RoboPlus Motion (``.mtn``, versions 1.00 and 1.01) import.

The format, as the files in ``shared/data/mtn`` show it: header lines (``type=motion``,
``version=``, ``enable=`` 26 flags for servo ids 0-25, and in 1.01 ``motor_type=``), then 255
pages, each ``page_begin``, ``name=``, ``compliance=``, ``play_param=NEXT EXIT REPEAT SPEED_RATE
INERTIAL_FORCE``, up to 7 ``step=`` lines (26 tick positions, PAUSE s, PLAY s) and ``page_end``.

Each non-empty page becomes a motion: its first step is keyframe 0; every later step is reached
PLAY / SPEED_RATE seconds after the previous one has been held for its PAUSE. The first step's
PLAY time is the time to come from wherever the robot was; it becomes the ``transition_s`` of
that page in a sequence. A page that repeats, or links on with NEXT, also gets a sequence file.
"""

from __future__ import annotations

import os
import re
import unicodedata
from dataclasses import dataclass
from pathlib import Path

from motionkit.errors import InputError, ProfileError
from motionkit.files import read_bytes, resolve
from motionkit.profiles.robot import Robot
from motionkit.profiles.writer import MotionText, SequenceText

SLOTS = 26  # servo ids 0..25
MAX_SECONDS = 1e4  # a step's PAUSE or PLAY time, seconds (RoboPlus itself stops far below)


@dataclass(frozen=True)
class Step:
    """One step of a RoboPlus page: ticks of ids 0..25, pause and play time."""

    ticks: tuple[int, ...]  # one per id 0..25
    pause_s: float
    play_s: float


@dataclass(frozen=True)
class Page:
    """One RoboPlus page: number, name, the pages it runs next or on exit, repeat and speed, its steps."""

    number: int  # 1..255, in file order
    name: str
    next_page: int  # 0: none
    exit_page: int
    repeat: int
    speed_rate: float
    inertial_force: int
    steps: tuple[Step, ...]


@dataclass(frozen=True)
class MtnFile:
    """A parsed .mtn file: its path, version, the enabled servo ids and the pages."""

    path: Path
    version: str
    enabled: tuple[int, ...]  # servo ids marked in enable=
    pages: tuple[Page, ...]


def _numbers(text: str, count: int, file: str, line: int, what: str) -> list[str]:
    cells = text.split()
    if len(cells) != count:
        raise ProfileError(file, f"line {line}: {what} has {len(cells)} values, expected {count}")
    return cells


def parse_mtn(path: Path) -> MtnFile:
    """Read a RoboPlus Motion file; ProfileError names the line of anything malformed."""
    file = str(path)
    try:
        text = read_bytes(path, "motion file").decode("utf-8-sig")
    except InputError as err:
        raise ProfileError(file, str(err).removeprefix(f"{file}: ")) from None
    except UnicodeDecodeError as err:
        raise ProfileError(file, f"not UTF-8 text (byte {err.start})") from None
    header: dict[str, str] = {}
    pages: list[Page] = []
    current: dict[str, object] | None = None
    steps: list[Step] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        key, _, value = line.partition("=")
        try:
            if line == "page_begin":
                if current is not None:
                    raise ValueError("page_begin inside a page")
                current, steps = {"name": "", "play": "0 0 1 1.0 32"}, []
            elif line == "page_end":
                if current is None:
                    raise ValueError("page_end outside a page")
                pages.append(_page(len(pages) + 1, current, steps, file, number))
                current = None
            elif current is None:
                header[key] = value
            elif key == "name":
                current["name"] = value.strip()
            elif key == "play_param":
                current["play"] = value
            elif key == "step":
                cells = _numbers(value, SLOTS + 2, file, number, "step")
                pause, play = _seconds(cells[-2], "PAUSE"), _seconds(cells[-1], "PLAY")
                steps.append(Step(_ticks(cells[:SLOTS]), pause, play))
            elif key != "compliance":
                raise ValueError(f"unexpected line {line!r}")
        except ValueError as err:
            raise ProfileError(file, f"line {number}: {err}") from None
    if header.get("type") != "motion" or header.get("version") not in ("1.00", "1.01"):
        raise ProfileError(file, "not a RoboPlus Motion file (type=motion, version=1.00 or 1.01)")
    if current is not None:
        raise ProfileError(file, "the last page has no page_end")
    flags = _numbers(header.get("enable", ""), SLOTS, file, 3, "enable")
    enabled = tuple(i for i, flag in enumerate(flags) if flag == "1")
    if not enabled:
        raise ProfileError(file, "enable= marks no servo id: the file moves nothing")
    return MtnFile(path, header["version"], enabled, tuple(pages))


def _seconds(cell: str, what: str) -> float:
    """A step's PAUSE or PLAY time: a number of seconds, 0..MAX_SECONDS."""
    value = float(cell)
    if not 0 <= value <= MAX_SECONDS:  # NaN too
        raise ValueError(f"{what} time {cell[:20]} is not a number of seconds in 0..{MAX_SECONDS:g}")
    return value


def _page(number: int, fields: dict[str, object], steps: list[Step], file: str, line: int) -> Page:
    play = _numbers(str(fields["play"]), 5, file, line, "play_param")
    speed = float(play[3])
    if not 0 < speed <= 100:  # NaN too
        raise ValueError(f"page {number}: SPEED_RATE must be a number in 0 < x <= 100, got {play[3][:20]}")
    return Page(
        number=number,
        name=str(fields["name"]),
        next_page=int(play[0]),
        exit_page=int(play[1]),
        repeat=int(play[2]),
        speed_rate=speed,
        inertial_force=int(play[4]),
        steps=tuple(steps),
    )


def slug(page: Page) -> str:
    """A file name for a page: ``007-bow``; non-ASCII names keep only their ASCII part."""
    ascii_name = unicodedata.normalize("NFKD", page.name).encode("ascii", "ignore").decode()
    words = re.sub(r"[^a-z0-9]+", "-", ascii_name.lower()).strip("-")
    return f"{page.number:03d}-{words}" if words else f"{page.number:03d}"


MAX_TICK = 65_535  # a step's position is a servo's two-byte Goal Position


def _ticks(cells: list[str]) -> tuple[int, ...]:
    """A step's positions, ids 0..25: whole numbers of ticks a servo can hold (0..MAX_TICK)."""
    ticks = []
    for servo_id, cell in enumerate(cells):
        value = int(cell) if len(cell) <= 12 and cell.lstrip("-").isdigit() else None
        if value is None or not 0 <= value <= MAX_TICK:
            shown = cell if len(cell) <= 20 else f"{cell[:12]}... ({len(cell)} characters)"
            raise ValueError(f"step position of id {servo_id} is {shown}, not a servo position 0..{MAX_TICK}")
        ticks.append(value)
    return tuple(ticks)


def keyframes(page: Page, robot: Robot, enabled: tuple[int, ...]) -> tuple[list[float], list[list[float]], list[str]]:
    """Times, poses (degrees, robot joint order of the enabled ids) and comments of one page."""
    by_id = {j.id: j for j in robot.joints}
    joints = [by_id[i] for i in enabled]
    times: list[float] = []
    poses: list[list[float]] = []
    notes: list[str] = []
    t = 0.0
    for index, step in enumerate(page.steps):
        pose = [float(j.degrees_from_ticks(step.ticks[j.id])) for j in joints]
        if index:
            play = step.play_s / page.speed_rate
            if play <= 0:
                raise ValueError(f"step {index + 1} has PLAY time {step.play_s}: a jump, not a motion")
            t += play
        times.append(t)
        poses.append(pose)
        notes.append(f"step {index + 1}: PLAY {step.play_s:g} s, PAUSE {step.pause_s:g} s")
        if step.pause_s > 0:
            t += step.pause_s
            times.append(t)
            poses.append(pose)
            notes.append(f"step {index + 1} held for its PAUSE")
    if len(times) == 1:  # a page of one pose: hold it for the time RoboPlus takes to reach it
        hold = max(page.steps[0].play_s / page.speed_rate, 0.1)
        times.append(hold)
        poses.append(poses[0])
        notes.append(f"a one-pose page: the pose held {hold:g} s")
    return times, poses, notes


@dataclass(frozen=True)
class ImportReport:
    """What an import wrote (motion and sequence files) and the pages it skipped, a line each."""

    motions: tuple[Path, ...]
    sequences: tuple[Path, ...]
    skipped: tuple[str, ...]  # one line per page that could not become a motion


def _where(err: ProfileError, notes: list[str]) -> str:
    """The page's step and the joint an error in its motion file names, in the page's terms."""
    where = []
    if err.keyframe is not None and err.keyframe < len(notes):
        where.append(notes[err.keyframe].split(":")[0])  # "step 3", or "a one-pose page"
    if err.joint is not None:
        where.append(f"joint {err.joint}")
    return ", ".join(where) + ": " if where else ""


def import_mtn(mtn: MtnFile, robot: Robot, out: Path, method: str = "monotone") -> ImportReport:
    """Write one motion file per non-empty page, and sequence files for REPEAT and NEXT, each
    only once it loads (:func:`motionkit.profiles.write_motion`); a page or a sequence that does
    not load is skipped, and the report says why."""

    missing = [i for i in mtn.enabled if i not in {j.id for j in robot.joints}]
    if missing:
        raise ProfileError(
            str(robot.path),
            f"has no joint for servo id(s) {missing}, which {mtn.path.name} uses (--skip-id leaves an id out)",
        )
    made = [p for p in (out, *out.parents) if not p.exists()]  # the folders this import makes
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise InputError(f"{out}: cannot make the folder: {err.strerror}") from None
    try:
        return _import_pages(mtn, robot, out, method)
    finally:
        for folder in made:  # an import that wrote nothing leaves no folder behind
            if folder.is_dir() and not any(folder.iterdir()):
                folder.rmdir()


def _import_pages(mtn: MtnFile, robot: Robot, out: Path, method: str) -> ImportReport:
    from motionkit.profiles import write_motion  # the package's loader, which does not import this module

    relative = Path(os.path.relpath(resolve(Path(robot.path)), resolve(out)))
    by_id = {j.id: j.name for j in robot.joints}
    names = [by_id[i] for i in mtn.enabled]
    written: dict[int, Path] = {}
    skipped: list[str] = []
    for page in mtn.pages:
        if not page.steps:
            continue
        try:
            times, poses, notes = keyframes(page, robot, mtn.enabled)
        except ValueError as err:
            skipped.append(f"page {page.number} ({page.name or 'unnamed'}): {err}")
            continue
        text = MotionText(
            name=page.name or f"page {page.number}",
            robot=str(relative),
            joints=names,
            method=method,
            comments=[
                f"Imported from {mtn.path.name} (RoboPlus Motion {mtn.version}), page {page.number}.",
                f"SPEED_RATE {page.speed_rate:g} (PLAY times divided by it), REPEAT {page.repeat}, "
                f"NEXT {page.next_page}, EXIT {page.exit_page}, INERTIAL_FORCE {page.inertial_force}.",
                f"The first pose is reached in {page.steps[0].play_s / page.speed_rate:g} s from the previous one.",
            ],
            keyframes=[(t, pose, {}) for t, pose in zip(times, poses, strict=True)],
            keyframe_comments=dict(enumerate(notes)),
        )
        path = out / f"{slug(page)}.toml"
        try:
            write_motion(path, text.render())
        except ProfileError as err:
            skipped.append(f"page {page.number} ({page.name or 'unnamed'}): {_where(err, notes)}{err.message}")
            continue
        written[page.number] = path
    sequences: list[Path] = []
    for page in mtn.pages:
        if _starts_chain(page, written):
            path, sequence = _chain(mtn, page, written, out, relative)
            try:
                write_motion(path, sequence)
            except ProfileError as err:
                skipped.append(f"the sequence of page {page.number} ({page.name}): {err.message}")
                continue
            sequences.append(path)
    return ImportReport(tuple(written.values()), tuple(sequences), tuple(skipped))


def _starts_chain(page: Page, written: dict[int, Path]) -> bool:
    return page.number in written and bool(page.name) and (page.next_page != 0 or page.repeat > 1)


def _chain(mtn: MtnFile, first: Page, written: dict[int, Path], out: Path, robot: Path) -> tuple[Path, str]:
    """The sequence file (path and text) that follows NEXT from ``first`` until it ends or
    returns to a page already in the chain."""
    pages = {p.number: p for p in mtn.pages}
    parts: list[tuple[str, int, float | None, bool, float | None]] = []
    comments = [f"Page {first.number} ({first.name}) of {mtn.path.name} and the pages its NEXT links lead to."]
    seen: set[int] = set()
    page: Page | None = first
    while page is not None and page.number not in seen:
        if page.number not in written:
            comments.append(f"NEXT leads to page {page.number}, which has no motion: the chain ends there.")
            break
        seen.add(page.number)
        transition = page.steps[0].play_s / page.speed_rate if parts else None
        parts.append((written[page.number].name, max(page.repeat, 1), transition or None, False, None))
        page = pages.get(page.next_page) if page.next_page else None
    if page is not None and page.number in seen:
        comments.append(
            f"NEXT returns to page {page.number}: RoboPlus repeats this chain until stopped; it plays once here."
        )
    if first.exit_page:
        comments.append(f"RoboPlus EXIT page (played when stopped early): {first.exit_page}.")
    return out / f"{slug(first)}.sequence.toml", SequenceText(first.name, str(robot), parts, comments).render()
