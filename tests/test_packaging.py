"""What ``pip install motionkit`` gets: every package, the shipped robots and motions as package
data, and commands that run from any folder with nothing but the installed wheel."""

from __future__ import annotations

import shutil
import site
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from motionkit.errors import InputError
from motionkit.files import copy_shipped, shipped, shipped_files
from tests.paths import PROFILES, ROOT


def test_the_package_list_is_every_package_in_the_tree() -> None:
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    on_disk = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "motionkit").rglob("__init__.py")} | {
        "motionkit._profiles"
    }
    assert listed == on_disk


def test_the_shipped_files_are_the_checkouts_profiles_and_copy_without_replacing(tmp_path: Path) -> None:
    assert shipped() == PROFILES.resolve()
    expected = sorted(p.relative_to(PROFILES) for p in PROFILES.rglob("*") if p.is_file() and p.suffix != ".py")
    expected = [p for p in expected if "__pycache__" not in p.parts]
    assert shipped_files() == expected and len(expected) >= 30
    assert shipped("hexapod/tripod.toml").read_bytes() == (PROFILES / "hexapod" / "tripod.toml").read_bytes()
    with pytest.raises(InputError, match="no shipped file 'hexapod/../../pyproject.toml'; the shipped robots are arm,"):
        shipped("hexapod/../../pyproject.toml")
    written = copy_shipped(tmp_path / "mine")
    assert len(written) == len(expected)
    (tmp_path / "again").mkdir()
    (tmp_path / "again" / "hexapod").mkdir()
    (tmp_path / "again" / "hexapod" / "robot.toml").write_text("# my own hexapod\n")
    with pytest.raises(
        InputError, match=r"robot.toml is there already: copy into a new folder \(nothing was written\)"
    ):
        copy_shipped(tmp_path / "again")
    assert [p.name for p in (tmp_path / "again").rglob("*") if p.is_file()] == ["robot.toml"]
    assert (tmp_path / "again" / "hexapod" / "robot.toml").read_text() == "# my own hexapod\n"


def test_the_wheel_alone_runs_the_benchmarks_and_the_readme_commands_from_any_folder(tmp_path: Path) -> None:
    """Built from a copy of the checkout (a build writes beside its sources), installed in a
    fresh environment (its dependencies reached through this one's site-packages), then run in
    an empty folder: the profiles come from the wheel, not from a checkout."""
    source = tmp_path / "source"
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, source / name)
    for folder in ("motionkit", "profiles"):
        shutil.copytree(ROOT / folder, source / folder, ignore=shutil.ignore_patterns("__pycache__"))
    wheels = tmp_path / "wheels"
    build = [
        sys.executable,
        "-m",
        "pip",
        "wheel",
        "-q",
        "--no-deps",
        "--no-build-isolation",
        "-w",
        str(wheels),
        str(source),
    ]
    subprocess.run(build, check=True, capture_output=True, timeout=300)
    (wheel,) = wheels.glob("motionkit-*.whl")
    env = tmp_path / "env"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(env)], check=True, timeout=120)
    python = env / "bin" / "python"
    ours = Path(
        subprocess.run(
            [str(python), "-c", "import site; print(site.getsitepackages()[0])"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    )
    (ours / "dependencies.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    install = [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(ours), str(wheel)]
    subprocess.run(install, check=True, capture_output=True, timeout=300)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()

    def motionkit(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [str(python), "-m", "motionkit", *args], cwd=elsewhere, capture_output=True, text=True, timeout=300
        )

    where = subprocess.run(
        [str(python), "-c", "import motionkit; print(motionkit.__file__)"],
        cwd=elsewhere,
        capture_output=True,
        text=True,
    )
    assert where.stdout.startswith(str(ours)), where  # the wheel's motionkit, not the checkout's
    listed = motionkit("shipped")
    assert listed.returncode == 0 and "hexapod/tripod.toml" in listed.stdout and str(ours) in listed.stdout, listed
    moves = motionkit("bench", "moves", "--plans", "10")  # its default robot: the shipped hexapod
    assert moves.returncode in (0, 1) and "rest to rest" in moves.stdout, moves.stderr  # (1: a target missed)
    assert motionkit("shipped", "--copy", "profiles").returncode == 0
    check = motionkit("check", "profiles/hexapod/tripod.toml")  # as the README writes it
    assert check.returncode == 0 and "OK: every joint stays within" in check.stdout, check.stderr


def test_import_motionkit_loads_no_files_player_live_robot_or_bus_until_asked() -> None:
    """``import motionkit`` loaded the live robot, the player, Ruckig, subprocess and shared
    memory (170 ms, against numpy's 70); they load on first use, and are the same objects then."""
    heavy = ("motionkit.live", "motionkit.player", "motionkit.moves", "motionkit.profiles", "motionkit.retime")
    heavy += ("motionkit.bus", "ruckig", "subprocess", "multiprocessing", "tempfile")
    probe = (
        "import sys, motionkit\n"
        f"print(sorted(m for m in sys.modules if m.startswith({heavy!r})))\n"
        "from motionkit.live import connect\n"
        "print(motionkit.connect is connect, 'connect' in dir(motionkit))\n"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, check=True)
    assert done.stdout.splitlines() == ["[]", "True True"], done.stdout


def test_motionkit_shipped_stays_the_function_after_it_has_found_a_file() -> None:
    """The data package was named motionkit.shipped: finding a file imported it, and the module
    took the place of the function, so a second mk.shipped(...) was "'module' object is not
    callable" (the README's example, run after another test, found it)."""
    import importlib

    import motionkit as mk

    first = mk.shipped("hexapod/tripod.toml")
    importlib.import_module("motionkit._profiles")
    assert callable(mk.shipped) and mk.shipped("hexapod/tripod.toml") == first
