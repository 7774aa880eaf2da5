"""``motionkit preview``: frames read back from the GIF, the tips drawn where kinematics puts them."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from motionkit.profiles import load_motion
from tests.clirun import run
from tests.paths import PROFILES

pytest.importorskip("matplotlib")
Image = pytest.importorskip("PIL.Image")

BOW = PROFILES / "bioloid-gp" / "056-bow.toml"
TIP = np.array([0x2C, 0xA0, 0x2C])  # the tips' green


def test_a_preview_has_duration_times_fps_frames_and_draws_each_tip_where_it_is(tmp_path: Path) -> None:
    from motionkit.preview import render

    motion = load_motion(BOW)
    out = tmp_path / "bow.gif"
    drawn = render(motion, out, "side", fps=20.0)
    image = Image.open(out)
    assert image.n_frames == drawn.times_s.size == round(motion.duration_s * 20.0)
    assert len(drawn.tips) == 4  # two hands, two feet
    for k in (0, image.n_frames // 2, image.n_frames - 1):
        image.seek(k)
        pixels = np.asarray(image.convert("RGB")).astype(int)
        for x, y in drawn.tip_pixels[k]:
            near = pixels[int(y) - 2 : int(y) + 3, int(x) - 2 : int(x) + 3].reshape(-1, 3)
            assert (np.abs(near - TIP).sum(axis=1) < 60).any(), (k, x, y)
    # the tips move as the motion moves them: the hands' pixels in the first and middle frames differ
    assert np.abs(drawn.tip_pixels[0] - drawn.tip_pixels[len(drawn.tip_pixels) // 2]).max() > 5


def test_preview_on_the_command_line_and_its_refusals(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, _, err = run(capsys, "preview", str(BOW), "-o", str(tmp_path / "bow.png"), "--fps", "10")
    assert code == 0, err
    assert Image.open(tmp_path / "bow.png").size == (6 * 640, 640)  # six frames side by side
    no_urdf = PROFILES / "bioloid" / "025-sit-down.toml"  # the Premium humanoid has no URDF
    code, _, err = run(capsys, "preview", str(no_urdf), "-o", str(tmp_path / "sit.gif"))
    assert code == 2 and "the robot has no urdf" in err
    assert not (tmp_path / "sit.gif").exists()
    code, _, err = run(capsys, "preview", str(BOW), "-o", str(tmp_path / "bow.mp3"))
    assert code == 2 and "a preview is written as .gif or .png" in err
    code, _, err = run(capsys, "preview", str(BOW), "-o", str(tmp_path / "bow.gif"), "--view", "below")
    assert code == 2 and "--view must be one of front, side, top, iso" in err


SHIPPED = sorted(p for p in PROFILES.glob("*/*.toml") if p.name != "robot.toml" and p.parent.name != "bioloid")


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_every_shipped_motion_with_a_urdf_previews(tmp_path: Path, path: Path) -> None:
    from motionkit.preview import render

    motion = load_motion(path)
    assert motion.robot.urdf is not None  # every shipped robot but the Premium humanoid has one
    out = tmp_path / "preview.gif"
    drawn = render(motion, out, "iso", fps=2.0, size_px=(200, 200))
    assert Image.open(out).n_frames == drawn.times_s.size == max(round(motion.duration_s * 2.0), 1)


def test_a_joint_beyond_a_limit_is_drawn_red_at_those_moments(tmp_path: Path) -> None:
    from motionkit.preview import LIMIT_COLOUR, _at_limits, render

    scan = (PROFILES / "pan-tilt" / "scan.toml").read_text(encoding="utf-8")
    fast = tmp_path / "fast.toml"  # the scan in a fifth of its time: beyond the limits at moments
    text = scan.replace('robot = "robot.toml"', f'robot = "{PROFILES / "pan-tilt" / "robot.toml"}"')
    text = re.sub(
        r"t_s = ([0-9.]+)", lambda m: f"t_s = {float(m.group(1)) / 5}", text.replace("period_s = 8.0", "period_s = 1.6")
    )
    fast.write_text(text, encoding="utf-8")
    motion = load_motion(fast)
    out = tmp_path / "fast.gif"
    drawn = render(motion, out, "iso", fps=20.0, size_px=(300, 300))
    red = np.array([int(LIMIT_COLOUR[i : i + 2], 16) for i in (1, 3, 5)])
    image = Image.open(out)
    reds = []
    for k in range(image.n_frames):
        image.seek(k)
        pixels = np.asarray(image.convert("RGB")).astype(int).reshape(-1, 3)
        reds.append(int((np.abs(pixels - red).sum(axis=1) < 40).sum()))
    over = _at_limits(motion, drawn.times_s).any(axis=1)
    assert over.any() and not over.all()  # the case has both kinds of frame
    assert len(reds) == drawn.times_s.size
    for k, count in enumerate(reds):  # red exactly while a joint is at or over a limit
        assert (count > 0) == bool(over[k]), k
