"""Hostile input: each case an adversarial user found, run through the real command line in
this process. Bad input ends in exit 2 and one line naming the file, the key and what is
allowed; what is written loads back; nothing that was there is destroyed.

The files are in tests/data/hostile/ (each says, in its first line, what it once did); the
cases that need the file system (links, FIFOs, devices, a huge CSV cell) are made here.
"""

from __future__ import annotations

import os
import re
import stat
import tomllib
from pathlib import Path

import numpy as np
import pytest

from motionkit.errors import ProfileError
from motionkit.profiles import load_motion
from tests.clirun import run
from tests.paths import BIOLOID, PAN_TILT, PROFILES, ROOT, copy_files

HOSTILE = ROOT / "tests" / "data" / "hostile"
SCAN = PROFILES / "pan-tilt" / "scan.toml"


def refused(capsys: pytest.CaptureFixture[str], *args: str) -> str:
    """The one line of a run that must exit 2."""
    code, _, err = run(capsys, *args)
    lines = err.splitlines()
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("motionkit: "), err
    return lines[0]


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("period-400-digits.toml", r"period_s is 1000.*\(401 characters\); allowed 0.001..1e\+06"),
        ("empty-sequence.toml", r"a sequence needs at least one \[\[sequence\]\] table"),
        ("nested-1000-deep.toml", r"arrays or tables nested more than 16 deep"),
        ("loops-2-63.toml", r"loops is 9223372036854775807; allowed 1..10,000"),
        ("loops-1e9.toml", r"loops is 1000000000; allowed 1..10,000"),
        ("tension-1e308.toml", r"tension is 1e\+308; allowed -1..1"),
        ("pose-nan.toml", r"keyframe 2: joint pan: pose_deg is nan; numbers must be finite"),
        ("t-inf.toml", r"keyframe 2: t_s is inf; numbers must be finite"),
        ("keyframes-1e-300-apart.toml", r"keyframe 1: t_s \(1e-300\) is 1e-300 s after keyframe 0; at least 1e-06 s"),
        ("tiny-limit/scan.toml", r"robot.toml: joint pan: max_velocity_deg_s is 4.94066e-324; allowed 0.001..1e\+06"),
    ],
)
def test_a_hostile_motion_file_is_one_line_and_exit_2_for_every_command(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, name: str, message: str
) -> None:
    path = HOSTILE / name
    for args in (
        ["check", str(path)],
        ["check", "--json", str(path)],
        ["export", str(path), "--rate", "50", "-o", str(tmp_path / "out.csv")],
        ["retime", str(path), "-o", str(tmp_path / "out.toml")],
        ["plot", str(path), "-o", str(tmp_path / "out.png")],
        ["info", str(path)],
    ):
        line = refused(capsys, *args)
        assert str(path) in line or "robot.toml" in line, line
        assert re.search(message, line), line
    assert list(tmp_path.iterdir()) == []  # nothing written


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["export", str(SCAN), "--rate", "1e9"], r"'--rate': 1e\+09 is outside 0 < x <= 100000 Hz"),
        (["export", str(SCAN), "--rate", "nan"], r"'--rate': nan is outside"),
        (["export", str(SCAN), "--rate", "10", "--loops", "100000"], r"'--loops'"),
        (["play", str(SCAN), "--speed", "1e-300"], r"'--speed': 1e-300 is outside 0.01 <= x <= 100"),
        (["play", str(SCAN), "--rate", "inf"], r"'--rate': inf is outside"),
        (["simulate", str(SCAN), "--rate", "0"], r"'--rate': 0 is outside"),
        (["demo", "--rate", "-1"], r"'--rate': -1 is outside"),
        (["plot", str(SCAN), "--size", "100000x100000"], r"--size must be WIDTHxHEIGHT in pixels, 100 to 10000"),
        (["emulate", "--robot", str(PAN_TILT), "--start-deg", "nan,0"], r"--start-deg: pan at nan deg is outside"),
        (["emulate", "--robot", str(PAN_TILT), "--late", "nan"], r"'--late': nan is outside 0 <= x <= 1"),
        (["emulate", "--robot", str(PAN_TILT), "--faults-from", "nan"], r"'--faults-from': nan is outside"),
        (["emulate", "--robot", str(PAN_TILT), "--late-ms", "-5"], r"'--late-ms': -5 is outside"),
        (["emulate", "--robot", str(PAN_TILT), "--hardware-error", "1:0x20@nan"], r"--hardware-error takes ID:BITS"),
        (["emulate", "--robot", str(PAN_TILT), "--watchdog-trip", "1@-2"], r"--watchdog-trip takes ID@SECONDS"),
        (["emulate", "--robot", str(PAN_TILT), "--watchdog-trip", "one"], r"--watchdog-trip takes ID@SECONDS"),
        (["play", str(SCAN), "--start-deg", "1e9,0"], r"--start-deg: pan at 1e\+09 deg is outside"),
        (["import", "csv", str(SCAN), "--robot", str(PAN_TILT), "-o", "x.toml", "--period", "nan"], r"'--period'"),
        (["export"], r"Missing argument 'motion'. \(see motionkit export --help\)"),
        (["no-such-command"], r"No such command 'no-such-command'"),
    ],
)
def test_a_hostile_option_is_one_line_and_exit_2(
    capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    assert re.search(message, refused(capsys, *args))


def test_files_that_are_not_regular_files_are_refused_by_name(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    loop = tmp_path / "loop"
    loop.symlink_to(tmp_path / "loop2")
    (tmp_path / "loop2").symlink_to(loop)
    robot_in_loop = tmp_path / "motion.toml"
    robot_in_loop.write_text(SCAN.read_text(encoding="utf-8").replace('"robot.toml"', f'"{loop.name}"'))
    assert "the CSV file is a FIFO" in refused(
        capsys, "import", "csv", str(fifo), "--robot", str(PAN_TILT), "-o", "x.toml"
    )
    assert "is a FIFO" in refused(capsys, "import", "mtn", str(fifo), "--robot", str(BIOLOID), "--out", str(tmp_path))
    assert "a character device" in refused(
        capsys, "import", "mtn", "/dev/zero", "--robot", str(BIOLOID), "--out", str(tmp_path)
    )
    assert "is a directory" in refused(capsys, "check", str(tmp_path))
    assert "a loop of symbolic links" in refused(capsys, "check", str(robot_in_loop))
    assert "a loop of symbolic links" in refused(capsys, "check", str(loop))


def test_a_file_over_the_size_bound_is_refused_before_it_is_read(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    from motionkit.files import MAX_FILE_BYTES

    big = tmp_path / "big.toml"
    with big.open("wb") as out:
        out.truncate(MAX_FILE_BYTES + 1)  # sparse: nothing of it on disk
    assert f"at most {MAX_FILE_BYTES:,} are read" in refused(capsys, "check", str(big))


def test_outputs_that_are_not_regular_files_are_refused_and_left_as_they_were(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    fifo = tmp_path / "fifo.csv"
    os.mkfifo(fifo)
    csv = tmp_path / "keys.csv"
    csv.write_text("t_s,pan_deg,tilt_deg\n0,0,0\n1,10,5\n", encoding="utf-8")
    import_csv = ["import", "csv", str(csv), "--robot", str(PAN_TILT), "-o"]
    assert "is a character device; motionkit writes regular files only" in refused(capsys, *import_csv, "/dev/null")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert "is a FIFO" in refused(capsys, "export", str(SCAN), "--rate", "10", "-o", str(fifo))
    assert stat.S_ISFIFO(fifo.stat().st_mode)
    assert "is a directory" in refused(capsys, "retime", str(SCAN), "-o", str(tmp_path))
    assert "the folder" in refused(capsys, "plot", str(SCAN), "-o", str(tmp_path / "missing" / "x.png"))
    assert "a plot is written as .png, .svg or .pdf" in refused(
        capsys, "plot", str(SCAN), "-o", str(tmp_path / "x.txt")
    )
    assert "is a directory" in refused(capsys, "play", str(SCAN), "--log", str(tmp_path))


def test_a_link_is_written_through_and_new_files_get_the_users_mode(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    real = tmp_path / "real.toml"
    real.write_text("old\n", encoding="utf-8")
    real.chmod(0o640)
    link = tmp_path / "link.toml"
    link.symlink_to(real.name)
    code, _, err = run(capsys, "retime", str(SCAN), "-o", str(link))
    assert code == 0, err
    assert link.is_symlink() and real.read_text(encoding="utf-8").startswith("# Retimed")
    assert stat.S_IMODE(real.stat().st_mode) == 0o640  # a replaced file keeps its mode
    old = os.umask(0o022)
    try:
        code, _, err = run(capsys, "export", str(SCAN), "--rate", "10", "-o", str(tmp_path / "new.csv"))
    finally:
        os.umask(old)
    assert code == 0, err
    assert stat.S_IMODE((tmp_path / "new.csv").stat().st_mode) == 0o644
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.toml", "new.csv", "real.toml"]  # no temporaries


def test_a_refused_play_keeps_the_old_log(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    log = tmp_path / "run.csv"
    log.write_text("the last run's telemetry\n", encoding="utf-8")
    line = refused(capsys, "play", str(SCAN), "--port", str(tmp_path / "no-such-port"), "--log", str(log))
    assert "no-such-port" in line
    assert log.read_text(encoding="utf-8") == "the last run's telemetry\n"
    assert "'--speed'" in refused(capsys, "play", str(SCAN), "--speed", "0", "--log", str(log))
    assert log.read_text(encoding="utf-8") == "the last run's telemetry\n"


def test_a_plot_that_fails_midway_leaves_the_old_image(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("matplotlib")
    from matplotlib.figure import Figure

    image = tmp_path / "motion.png"
    image.write_bytes(b"\x89PNG\r\n\x1a\nthe old image")

    def killed(self: Figure, path: Path, **_: object) -> None:
        Path(path).write_bytes(b"\x89PNG\r\n\x1a\nhalf")
        raise KeyboardInterrupt  # as if the user stopped it mid-write

    monkeypatch.setattr(Figure, "savefig", killed)
    code, _, _ = run(capsys, "plot", str(SCAN), "-o", str(image))
    assert code == 130
    assert image.read_bytes() == b"\x89PNG\r\n\x1a\nthe old image"
    assert [p.name for p in tmp_path.iterdir()] == ["motion.png"]


def test_a_csv_cell_over_the_csv_modules_limit_names_its_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    csv = tmp_path / "big.csv"
    csv.write_text("t_s,pan_deg,tilt_deg\n0,0,0\n1," + "1" * 140_000 + ",0\n", encoding="utf-8")
    line = refused(capsys, "import", "csv", str(csv), "--robot", str(PAN_TILT), "-o", str(tmp_path / "o.toml"))
    assert f"{csv}: line 3: field larger than field limit" in line
    assert not (tmp_path / "o.toml").exists()


def test_import_csv_errors_name_the_csv_and_its_line(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    csv = tmp_path / "keys.csv"
    csv.write_text("t_s,pan_deg,tilt_deg\n0,0,0\n\n1,200,0\n", encoding="utf-8")
    line = refused(capsys, "import", "csv", str(csv), "--robot", str(PAN_TILT), "-o", str(tmp_path / "o.toml"))
    assert line == f"motionkit: {csv}: joint pan: line 4: 200 deg is outside the joint's limits -90..90 deg"
    csv.write_text("t_s,pan_deg,tilt_deg\n0,0,0\n1,10,0\n2,20,0\n", encoding="utf-8")
    line = refused(
        capsys, "import", "csv", str(csv), "--robot", str(PAN_TILT), "-o", str(tmp_path / "o.toml"), "--period", "1"
    )
    assert line.startswith(f"motionkit: {csv}: period_s (1) must be longer than"), line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keys.csv"]  # no temporary left, nothing written


@pytest.mark.parametrize("derivatives", [False, True])
def test_import_csv_reads_what_export_writes(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, derivatives: bool
) -> None:
    exported = tmp_path / "scan.csv"
    flags = ["--derivatives"] if derivatives else []
    assert run(capsys, "export", str(SCAN), "--rate", "20", "-o", str(exported), *flags)[0] == 0
    out = tmp_path / "again.toml"
    code, _, err = run(capsys, "import", "csv", str(exported), "--robot", str(PAN_TILT), "-o", str(out))
    assert code == 0, err
    again = load_motion(out)
    columns = np.loadtxt(exported, delimiter=",", skiprows=1)
    assert again.joints == ("pan", "tilt")
    assert np.allclose(np.degrees(again.curve()(columns[:, 0])), columns[:, 1:3], atol=1e-6)


def test_export_keeps_the_name_it_was_given(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out = tmp_path / "o.NPZ"
    assert run(capsys, "export", str(SCAN), "--rate", "10", "-o", str(out))[0] == 0
    assert [p.name for p in tmp_path.iterdir()] == ["o.NPZ"]
    with np.load(out) as data:
        assert data.files == ["t_s", "pan_deg", "tilt_deg"] and data["t_s"].size == 81


def test_retime_of_a_file_with_a_newline_in_its_name_writes_valid_toml(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    odd = tmp_path / "two\nlines.toml"
    odd.write_text(SCAN.read_text(encoding="utf-8").replace('"robot.toml"', f'"{PAN_TILT}"'), encoding="utf-8")
    out = tmp_path / "out.toml"
    code, _, err = run(capsys, "retime", str(odd), "-o", str(out))
    assert code == 0, err
    tomllib.loads(out.read_text(encoding="utf-8"))
    assert "two\\nlines.toml" in out.read_text(encoding="utf-8")
    assert run(capsys, "check", str(out))[0] == 0


def test_mtn_numbers_that_are_not_times_are_refused_with_their_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    for name, message in (
        ("mtn-play-nan.mtn", "line 10: PLAY time nan is not a number of seconds in 0..10000"),
        ("mtn-pause-inf.mtn", "line 10: PAUSE time inf is not a number of seconds in 0..10000"),
        ("mtn-speed-nan.mtn", "SPEED_RATE must be a number in 0 < x <= 100, got nan"),
        ("mtn-nothing-enabled.mtn", "enable= marks no servo id: the file moves nothing"),
    ):
        line = refused(capsys, "import", "mtn", str(HOSTILE / name), "--robot", str(BIOLOID), "--out", str(tmp_path))
        assert message in line, line
    assert list(tmp_path.iterdir()) == []


def test_mtn_pages_are_written_only_when_they_load_and_the_rest_said_skipped(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    code, out, err = run(
        capsys, "import", "mtn", str(HOSTILE / "mtn-repeat-1e9.mtn"), "--robot", str(BIOLOID), "--out", str(tmp_path)
    )
    assert code == 0, err
    assert "1 motions and 0 sequences written" in out
    assert err.strip() == "skipped the sequence of page 1 (wave): loops is 1000000000; allowed 1..10,000"
    assert [p.name for p in tmp_path.iterdir()] == ["001-wave.toml"]
    code, out, err = run(
        capsys, "import", "mtn", str(HOSTILE / "mtn-name-del.mtn"), "--robot", str(BIOLOID), "--out", str(tmp_path)
    )
    assert code == 0, err
    (written,) = (p for p in tmp_path.iterdir() if p.name != "001-wave.toml")
    assert load_motion(written).name == "wave\x7fhello"  # escaped in the file, itself once loaded


def test_the_documented_ranges_are_the_loaders_ranges() -> None:
    from motionkit.families.keyframes import MIN_SPACING_S
    from motionkit.files import MAX_FILE_BYTES
    from motionkit.profiles.schema import MAX_DEPTH, MAX_MAGNITUDE, RANGES
    from motionkit.profiles.sequence import MAX_SEGMENTS

    text = (ROOT / "docs" / "formats.md").read_text(encoding="utf-8")
    table = text[text.index("| key | lowest | highest |") :].split("\n\n")[0].splitlines()[2:]
    documented = {}
    for row in table:
        keys, low, high = (cell.strip() for cell in row.strip("|").split("|"))
        for key in keys.split(","):
            documented[key.strip().strip("`")] = (float(low), float(high))
    assert documented == RANGES
    assert f"at least {MIN_SPACING_S:.0e}".replace("e-0", "e-") + " s apart" in text
    assert f"at most {MAX_FILE_BYTES // 2**20} MiB" in text and f"nest at most {MAX_DEPTH} deep" in text
    assert (
        f"at most {MAX_MAGNITUDE:.0e}".replace("e+0", "e") + " in size" in text
        and f"at most {MAX_SEGMENTS:,} curve segments" in text
    )


# ------------------------------------------------------------ outputs that name inputs
def _copy_pan_tilt(folder: Path) -> Path:
    """The pan-tilt profile (robot, URDF, scan) copied into ``folder``; the scan's path."""
    return copy_files(folder, PROFILES / "pan-tilt", "robot.toml", "pan-tilt.urdf", "scan.toml") / "scan.toml"


def _named(folder: Path, victim: Path, how: str) -> Path:
    """An output path that is ``victim``: as it is, through a symbolic link, a hard link, or a
    path that walks out of its folder and back."""
    if how == "same":
        return victim
    if how == "symlink":
        link = folder / "link.out"
        link.symlink_to(victim.name)
        return link
    if how == "hardlink":
        link = folder / "hard.out"
        os.link(victim, link)
        return link
    return folder / ".." / folder.name / victim.name


OVERWRITES = [
    ("retime", "robot.toml", lambda scan, out: ["retime", str(scan), "-o", str(out)]),
    ("retime", "scan.toml", lambda scan, out: ["retime", str(scan), "-o", str(out)]),
    (
        "import csv",
        "scan.csv",
        lambda scan, out: [
            "import",
            "csv",
            str(scan.with_suffix(".csv")),
            "--robot",
            str(scan.with_name("robot.toml")),
            "-o",
            str(out),
        ],
    ),
    (
        "import urdf",
        "pan-tilt.urdf",
        lambda scan, out: [
            "import",
            "urdf",
            str(scan.with_name("pan-tilt.urdf")),
            "--model",
            "XL330-M288",
            "--ids",
            "1,2",
            "--out",
            str(out),
        ],
    ),
    ("play --log", "robot.toml", lambda scan, out: ["play", str(scan), "--log", str(out)]),
    ("play --trace", "scan.toml", lambda scan, out: ["play", str(scan), "--trace", str(out)]),
    (
        "emulate --trace",
        "robot.toml",
        lambda scan, out: ["emulate", "--robot", str(scan.with_name("robot.toml")), "--trace", str(out)],
    ),
]


@pytest.mark.parametrize("how", ["same", "symlink", "hardlink", "dotdot"])
@pytest.mark.parametrize(("command", "victim", "args"), OVERWRITES, ids=[f"{c}-{v}" for c, v, _ in OVERWRITES])
def test_an_output_that_is_an_input_is_refused_and_the_input_kept(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str, victim: str, args: object, how: str
) -> None:
    """As ``cp`` refuses "are the same file": the output names a file the command reads, as it
    is, through a link or by another path; exit 2, one line, and every file as it was."""
    scan = _copy_pan_tilt(tmp_path)
    code, _, err = run(capsys, "export", str(scan), "--rate", "20", "-o", str(scan.with_suffix(".csv")))
    assert code == 0, err
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    out = _named(tmp_path, tmp_path / victim, how)
    line = refused(capsys, *args(scan, out))  # type: ignore[operator]
    assert "is a file this command reads" in line and "an output must not overwrite an input" in line
    for name, data in before.items():
        assert (tmp_path / name).read_bytes() == data, f"{name} changed"
    assert load_motion(scan).robot.path == scan.with_name("robot.toml")


def test_retiming_a_sequence_whose_parts_share_a_stem_keeps_them_apart(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """a/m.toml and b/m.toml used to become one m-retimed.toml, and the new sequence played the
    first part twice (exit 0). Now each source gets its own file, and the sequence written is
    proven to play the same poses in the same order."""
    from motionkit.profiles.retiming import same_poses

    for folder, pan in (("a", 40.0), ("b", -40.0)):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "m.toml").write_text(
            "\n".join(
                [
                    "[motion]",
                    f'name = "m{folder}"',
                    f'robot = "{PAN_TILT.as_posix()}"',
                    'method = "quintic"',
                    'joints = ["pan", "tilt"]',
                    "[[keyframe]]",
                    "t_s = 0.0",
                    "pose_deg = [0.0, 0.0]",
                    "[[keyframe]]",
                    "t_s = 0.2",
                    f"pose_deg = [{pan}, 10.0]",
                ]
            )
            + "\n",
            encoding="utf-8",
        )
    sequence = tmp_path / "seq.toml"
    parts = "".join(f'\n[[sequence]]\nmotion = "{p}"\n' for p in ("a/m.toml", "b/m.toml", "a/m.toml"))
    sequence.write_text(f'[motion]\nname = "s"\nrobot = "{PAN_TILT.as_posix()}"\n{parts}', encoding="utf-8")
    (tmp_path / "out").mkdir()
    out = tmp_path / "out" / "new.toml"
    code, _, err = run(capsys, "retime", str(sequence), "-o", str(out))
    assert code == 0, err
    before, after = load_motion(sequence), load_motion(out)
    names = [p.motion.path.name for p in after.parts]  # type: ignore[attr-defined]
    assert names[0] == names[2] != names[1]
    for old, new in zip(before.parts, after.parts, strict=True):  # type: ignore[attr-defined]
        np.testing.assert_array_equal(old.motion.poses_rad, new.motion.poses_rad)
    same_poses(before, after)  # type: ignore[arg-type]
    swapped = tmp_path / "out" / "swapped.toml"
    swapped.write_text(
        out.read_text(encoding="utf-8").replace(names[1], "TMP").replace(names[0], names[1]).replace("TMP", names[0]),
        encoding="utf-8",
    )
    with pytest.raises(ProfileError, match=r"sequence entry 0 \(b-m-retimed.toml\) is not m.toml on a new timing"):
        same_poses(before, load_motion(swapped))  # type: ignore[arg-type]


@pytest.mark.parametrize("command", ["retime", "import csv", "import urdf"])
def test_an_output_through_a_link_to_a_file_not_yet_there_loads_back_through_the_link(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str
) -> None:
    """out/deep/new.toml is a link to ../../elsewhere/new.toml, which is not there yet: the file is
    written at the link's target, and it loads back by either name (a file's references are
    relative to the file itself, however it is reached)."""
    (tmp_path / "p").mkdir()
    scan = _copy_pan_tilt(tmp_path / "p")
    (tmp_path / "out" / "deep").mkdir(parents=True)
    (tmp_path / "elsewhere").mkdir()
    link = tmp_path / "out" / "deep" / "new.toml"
    link.symlink_to(Path("..") / ".." / "elsewhere" / "new.toml")
    robot = scan.with_name("robot.toml")
    if command == "retime":
        args = ["retime", str(scan), "-o", str(link)]
    elif command == "import csv":
        assert run(capsys, "export", str(scan), "--rate", "10", "-o", str(scan.with_suffix(".csv")))[0] == 0
        args = ["import", "csv", str(scan.with_suffix(".csv")), "--robot", str(robot), "-o", str(link)]
    else:
        urdf = scan.with_name("pan-tilt.urdf")
        args = ["import", "urdf", str(urdf), "--model", "XL330-M288", "--ids", "1,2", "--out", str(link)]
    code, _, err = run(capsys, *args)
    assert code == 0, err
    assert link.is_symlink() and (tmp_path / "elsewhere" / "new.toml").is_file()
    for name in (link, tmp_path / "elsewhere" / "new.toml"):
        if command == "import urdf":
            from motionkit.profiles import load_robot

            assert load_robot(name).urdf == scan.with_name("pan-tilt.urdf").resolve()
        else:
            assert load_motion(name).robot.path.resolve() == robot.resolve()


def test_an_output_folder_that_cannot_be_written_is_refused_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """/proc/self takes no new file, even for root: `retime -o new.toml --plot /proc/self/r.png`
    used to write the motion, then refuse; `simulate --plot` ran and reported first. Now both
    are one line, exit 2, and nothing is written."""
    scan = _copy_pan_tilt(tmp_path)
    out = tmp_path / "new.toml"
    line = refused(capsys, "retime", str(scan), "-o", str(out), "--plot", "/proc/self/r.png")
    assert re.search(r"/proc/self/r.png: cannot write in /proc/\d+: permission denied", line), line
    assert not out.exists()
    code, stdout, err = run(capsys, "simulate", str(scan), "--plot", "/proc/self/r.png")
    assert code == 2 and len(err.splitlines()) == 1 and "permission denied" in err and not stdout


def test_an_import_that_writes_nothing_leaves_no_folder_and_says_so_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    source = tmp_path / "bad.mtn"
    page = "page_begin\nname=x\ncompliance=" + " ".join(["5"] * 26) + "\nplay_param=0 0 1 1.0 32\n"
    # two steps, the second reached in no time: a jump, not a motion, so the page is skipped
    step = "".join("step=" + " ".join(["512"] * 26) + f" 0.0 {play}\n" for play in (0.5, 0.0)) + "page_end\n"
    header = "type=motion\nversion=1.00\nenable=" + " ".join(["0"] + ["1"] * 18 + ["0"] * 7) + "\n"
    source.write_text(header + page + step, encoding="utf-8")
    out = tmp_path / "new" / "motions"
    line = refused(capsys, "import", "mtn", str(source), "--robot", str(BIOLOID), "--out", str(out))
    assert "no page could be imported (1 skipped; the first, page 1 (x):" in line and "nothing was written" in line
    assert not (tmp_path / "new").exists()


def _leaf(folder: Path) -> Path:
    leaf = folder / "leaf.toml"
    leaf.write_text(
        f'[motion]\nname = "leaf"\nrobot = "{PAN_TILT.as_posix()}"\nmethod = "quintic"\njoints = ["pan", "tilt"]\n'
        "[[keyframe]]\nt_s = 0.0\npose_deg = [0.0, 0.0]\n[[keyframe]]\nt_s = 1.0\npose_deg = [10.0, 5.0]\n",
        encoding="utf-8",
    )
    return leaf


def _sequence(path: Path, parts: list[str]) -> Path:
    body = "".join(f'\n[[sequence]]\nmotion = "{p}"\n' for p in parts)
    path.write_text(f'[motion]\nname = "{path.stem}"\nrobot = "{PAN_TILT.as_posix()}"\n{body}', encoding="utf-8")
    return path


def test_a_sequence_naming_its_parts_again_and_again_loads_each_file_once_and_is_bounded(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Four levels of 40 references (1.4 KB files) used to load 2.5 million parts: each file is
    read once, and the expanded size is refused before it is built."""
    import motionkit.profiles as profiles

    _leaf(tmp_path)
    below = "leaf.toml"
    for level in range(1, 5):
        below = _sequence(tmp_path / f"level{level}.toml", [below] * 40).name
    reads: list[Path] = []
    real = profiles.read_toml
    monkeypatch.setattr(profiles, "read_toml", lambda path, what: reads.append(Path(path)) or real(path, what))
    line = refused(capsys, "check", str(tmp_path / "level4.toml"))
    assert "curve segments long, more than 100,000" in line
    assert sorted(p.name for p in reads) == sorted({p.name for p in reads})  # each file read once
    assert len(reads) <= 5


def test_sequences_nested_deeper_than_the_bound_are_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """500 files each naming the next ended in RecursionError (exit 70)."""
    _leaf(tmp_path)
    below = "leaf.toml"
    for k in range(500):
        below = _sequence(tmp_path / f"s{k:03d}.toml", [below]).name
    line = refused(capsys, "check", str(tmp_path / below))
    assert "sequences nest more than 32 deep (s499.toml -> s498.toml" in line


def test_check_json_is_strict_json_with_unbounded_values_as_null_and_said(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A linear motion's acceleration steps are unbounded: `check --json` printed Infinity and
    "inf", which no strict parser takes. Now null, and the table lists the key as unbounded."""
    import json

    motion = tmp_path / "lin.toml"
    motion.write_text(
        f'[motion]\nname = "lin"\nrobot = "{PAN_TILT.as_posix()}"\nmethod = "linear"\njoints = ["pan", "tilt"]\n'
        + "".join(
            f"[[keyframe]]\nt_s = {t}\npose_deg = [{p}, 0.0]\n" for t, p in ((0.0, 0.0), (1.0, 10.0), (2.0, 0.0))
        ),
        encoding="utf-8",
    )
    code, out, _ = run(capsys, "check", str(motion), "--json")
    assert code == 1

    def refuse(constant: str) -> None:
        raise ValueError(f"not JSON: {constant}")

    document = json.loads(out, parse_constant=refuse)
    pan = document["joints"][0]
    assert pan["max_abs_acceleration_deg_s2"] is None and pan["unbounded"] == ["max_abs_acceleration_deg_s2"]
    assert pan["margins"]["acceleration"] is None and pan["margins"]["unbounded"] == ["acceleration"]
    violation = document["violations"][0]
    assert violation["value"] is None and violation["unbounded"] == ["value"] and violation["limit"] == 1500.0
    assert '"inf"' not in out and "Infinity" not in out
    code, text, _ = run(capsys, "check", str(motion))
    assert "pan: acceleration inf deg/s^2 at t=1.0000 s" in text


def test_info_reads_what_retime_writes_and_play_refuses_emulator_options_on_a_port(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`info` refused a retimed file's [timing] table; `play --port P --trace ... --start-deg ...`
    ignored the emulated chain's options on a real port."""
    out = tmp_path / "fast.toml"
    code, _, err = run(capsys, "retime", str(PROFILES / "hexapod" / "tripod.toml"), "-o", str(out))
    assert code == 0, err
    assert "[timing]" in out.read_text(encoding="utf-8")  # the path's own time-optimal timing
    code, text, err = run(capsys, "info", str(out))
    assert code == 0 and "motion 'tripod'" in text, err
    line = refused(
        capsys, "play", str(SCAN), "--port", "/dev/ttyUSB9", "--trace", str(tmp_path / "t.jsonl"), "--start-deg", "0,0"
    )
    assert "--trace and --start-deg go with the emulated chain (no --port), not with --port /dev/ttyUSB9" in line


def test_a_pose_of_1e_300_degrees_retimes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Found by the fuzz suite: a joint that moves by 1e-300 deg made the time-optimal profile's
    speed cap overflow (a numpy warning, exit 70); such a joint caps nothing."""
    copy_files(tmp_path, PROFILES / "arm", "robot.toml", "arm.urdf")
    text = (PROFILES / "arm" / "pick-and-place.toml").read_text(encoding="utf-8")
    motion = tmp_path / "pp.toml"
    motion.write_text(text.replace("[0.0, -30.0, 90.0, 30.0, 0.0, 0.0]", "[0.0, -30.0, 90.0, 30.0, 1e-300, 0.0]", 1))
    assert "1e-300" in motion.read_text()
    code, _, err = run(capsys, "retime", str(motion), "-o", str(tmp_path / "fast.toml"))
    assert code == 0, err
    assert run(capsys, "check", str(tmp_path / "fast.toml"))[0] == 0


def test_huge_numbers_in_a_urdf_or_a_mtn_step_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """An origin of 1e308 m overflowed the kinematics (exit 70), an axis of 1e300 its norm; a
    400-digit tick in a .mtn step was an OverflowError (exit 70)."""
    urdf = tmp_path / "big.urdf"
    joint = (
        "<joint name='j' type='revolute'><parent link='a'/><child link='b'/><origin xyz='{xyz}'/>"
        "<axis xyz='{axis}'/><limit lower='-1' upper='1' velocity='1'/></joint>"
    )
    out = tmp_path / "robot.toml"
    for xyz, axis, message in (
        ("1e308 1e308 0", "0 0 1", r"xyz: '1e308 1e308 0' holds a number beyond ±1e\+06"),
        ("0 0 0.1", "1e-320 0 0", r"its axis is zero"),
    ):
        urdf.write_text(f"<robot name='r'><link name='a'/><link name='b'/>{joint.format(xyz=xyz, axis=axis)}</robot>")
        line = refused(capsys, "import", "urdf", str(urdf), "--model", "XL430-W250", "--ids", "1", "--out", str(out))
        assert re.search(message, line), line
    urdf.write_text(
        f"<robot name='r'><link name='a'/><link name='b'/>{joint.format(xyz='0 0 0.1', axis='1e300 1e300 0')}</robot>"
    )
    assert run(capsys, "import", "urdf", str(urdf), "--model", "XL430-W250", "--ids", "1", "--out", str(out))[0] == 0
    mtn = tmp_path / "big.mtn"
    header = "type=motion\nversion=1.00\nenable=" + " ".join(["0"] + ["1"] * 18 + ["0"] * 7) + "\n"
    page = "page_begin\nname=x\ncompliance=" + " ".join(["5"] * 26) + "\nplay_param=0 0 1 1.0 32\n"
    step = "step=" + " ".join(["512"] * 3 + ["9" * 400] + ["512"] * 22) + " 0.0 0.5\npage_end\n"
    mtn.write_text(header + page + step, encoding="utf-8")
    line = refused(capsys, "import", "mtn", str(mtn), "--robot", str(BIOLOID), "--out", str(tmp_path / "m"))
    assert "step position of id 3 is 999999999999... (400 characters), not a servo position 0..65535" in line


def test_a_small_plot_says_nothing_of_matplotlibs_layout(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """At 100 x 100 pixels matplotlib's 'Tight layout not applied' UserWarning reached stderr:
    a library's warning never reaches a user raw."""
    pytest.importorskip("matplotlib")
    out = tmp_path / "small.png"
    code, _, err = run(capsys, "plot", str(PROFILES / "hexapod" / "tripod.toml"), "-o", str(out), "--size", "100x100")
    assert code == 0 and out.stat().st_size > 0
    assert "Warning" not in err and err.splitlines() == [
        "wrote " + str(out) + ": 6 joints (12 more; choose with --joints)"
    ]


@pytest.mark.parametrize("transition_s", [150.0, 1000.0, 2000.0, 5000.0, 1e4])
def test_a_transition_of_any_allowed_length_gives_one_answer(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], transition_s: float
) -> None:
    """Transitions of 1,000 s passed and of 2,000 s failed (a step found at the join), 3,000 s was
    exit 2 and 9,999 s exit 70: every length the format allows now takes its time, C2."""
    copy_files(tmp_path, PROFILES / "hexapod", "robot.toml", "stand-up.toml", "tripod.toml", "sit-down.toml")
    parts = "".join(
        f'[[sequence]]\nmotion = "{name}"\ntransition_s = {transition_s}\n\n'
        for name in ("stand-up.toml", "tripod.toml", "sit-down.toml")
    )
    path = tmp_path / "slow.toml"
    path.write_text(f'[motion]\nname = "slow"\nrobot = "robot.toml"\n\n{parts}')
    code, out, err = run(capsys, "check", str(path))
    assert code == 0 and err == "", err
    assert re.search(r"continuity: C2 at all \d+ knots", out), out
    motion = load_motion(path)
    alone = sum(load_motion(tmp_path / n).curve().duration_s for n in ("stand-up.toml", "tripod.toml", "sit-down.toml"))
    assert motion.curve().duration_s == pytest.approx(alone + 2 * transition_s, rel=1e-9)


ROBOT_EXTREMES = [
    ("min_deg = -90.0", "min_deg = -1e5"),
    ("max_deg = 90.0", "max_deg = 1e5"),
    ("max_velocity_deg_s = 300.0", "max_velocity_deg_s = 1e-3"),
    ("max_velocity_deg_s = 300.0", "max_velocity_deg_s = 1e6"),
    ("max_acceleration_deg_s2 = 1500.0", "max_acceleration_deg_s2 = 1e-3"),
    ("max_acceleration_deg_s2 = 1500.0", "max_acceleration_deg_s2 = 1e8\nmax_jerk_deg_s3 = 1e10"),
    ("max_acceleration_deg_s2 = 1500.0", "max_acceleration_deg_s2 = 1500.0\nmax_jerk_deg_s3 = 1e-3"),
    ('model = "XL330-M288"', 'model = "XL330-M288"\noffset_deg = 1e5'),
]


@pytest.mark.parametrize(("line", "extreme"), ROBOT_EXTREMES, ids=[e.split("\n")[-1] for _, e in ROBOT_EXTREMES])
def test_a_robot_at_the_ends_of_its_ranges_is_an_answer_never_a_crash(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], line: str, extreme: str
) -> None:
    """Numbers robot.toml allows must not overflow later, in any command: each run is an
    answer (0, 1 for a limit broken, 2 with one line), and what it writes loads back."""
    robot = (PAN_TILT.read_text()).replace(line, extreme, 1)
    assert robot != PAN_TILT.read_text()
    (tmp_path / "robot.toml").write_text(robot)
    motion = tmp_path / "scan.toml"
    motion.write_text(SCAN.read_text())
    for args in (
        ["check", str(motion)],
        ["check", "--json", str(motion)],
        ["retime", str(motion), "-o", str(tmp_path / "out.toml")],
        ["export", str(motion), "--rate", "50", "-o", str(tmp_path / "out.csv")],
        ["simulate", str(motion), "--loops", "1"],
        ["info", str(tmp_path / "robot.toml")],
    ):
        code, _, err = run(capsys, *args)
        assert code in (0, 1, 2), (args, err)
        if code == 2:
            assert len(err.splitlines()) == 1 and err.startswith("motionkit: "), err
    if (tmp_path / "out.toml").exists():
        load_motion(tmp_path / "out.toml")


@pytest.mark.parametrize(
    "args",
    [
        ["bench", "moves", "--robot", "nope.toml"],
        ["bench", "preview", "nope.toml"],
        ["scan", "--port", "/dev/null"],
        ["emulate", "--robot", str(PAN_TILT), "--start-deg", "500,0"],
        ["import", "urdf", str(ROOT / "profiles" / "arm" / "arm.urdf"), "--out", "r.toml", "--ids", "1"],
        ["play", str(SCAN), "--port", "/dev/nonexistent-port"],
    ],
    ids=lambda a: " ".join(a[:2]),
)
def test_commands_that_print_progress_say_nothing_but_the_error_when_they_exit_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch, args: list[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    refused(capsys, *args)
    assert list(tmp_path.iterdir()) == []
