"""``motionkit preview``: frames read back from the GIF, the tips drawn where kinematics puts them."""

from __future__ import annotations

import contextlib
import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from motionkit.profiles import load_motion
from tests.clirun import run
from tests.paths import BIOLOID, PROFILES, SHARED_DATA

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
    robot = tmp_path / "robot.toml"  # the Premium's robot.toml without its urdf = "..."
    robot.write_text(
        "".join(line for line in BIOLOID.read_text(encoding="utf-8").splitlines(True) if not line.startswith("urdf")),
        encoding="utf-8",
    )
    no_urdf = tmp_path / "sit.toml"
    no_urdf.write_text((PROFILES / "bioloid" / "025-sit-down.toml").read_text(encoding="utf-8"), encoding="utf-8")
    code, _, err = run(capsys, "preview", str(no_urdf), "-o", str(tmp_path / "sit.gif"))
    assert code == 2 and "the robot has no urdf" in err
    assert not (tmp_path / "sit.gif").exists()
    code, _, err = run(capsys, "preview", str(BOW), "-o", str(tmp_path / "bow.mp3"))
    assert code == 2 and "a preview is written as .gif, .mp4 or .png" in err
    code, _, err = run(capsys, "preview", str(BOW), "-o", str(tmp_path / "bow.gif"), "--view", "below")
    assert code == 2 and "--view must be one of front, side, top, iso" in err


SHIPPED = sorted(p for p in PROFILES.glob("*/*.toml") if p.name != "robot.toml")


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_every_shipped_motion_with_a_urdf_previews(tmp_path: Path, path: Path) -> None:
    from motionkit.preview import render

    motion = load_motion(path)
    assert motion.robot.urdf is not None  # every shipped robot has one
    out = tmp_path / "preview.gif"
    drawn = render(motion, out, "iso", fps=2.0, size_px=(200, 200))
    assert Image.open(out).n_frames == drawn.times_s.size == max(round(motion.duration_s * 2.0), 1)


RED = np.array([0xD6, 0x27, 0x28])  # LIMIT_COLOUR


def _red_pixels(image: object) -> list[int]:
    """How many pixels of each frame of a GIF are the limit's red."""
    counts = []
    for k in range(image.n_frames):  # type: ignore[attr-defined]
        image.seek(k)  # type: ignore[attr-defined]
        pixels = np.asarray(image.convert("RGB")).astype(int).reshape(-1, 3)  # type: ignore[attr-defined]
        counts.append(int((np.abs(pixels - RED).sum(axis=1) < 40).sum()))
    return counts


def test_a_joint_beyond_a_limit_is_drawn_red_at_those_moments(tmp_path: Path) -> None:
    from motionkit.limits import check_limits
    from motionkit.preview import render

    scan = (PROFILES / "pan-tilt" / "scan.toml").read_text(encoding="utf-8")
    fast = tmp_path / "fast.toml"  # the scan in a fifth of its time: beyond the limits at moments
    text = scan.replace('robot = "robot.toml"', f'robot = "{PROFILES / "pan-tilt" / "robot.toml"}"')
    text = re.sub(
        r"t_s = ([0-9.]+)", lambda m: f"t_s = {float(m.group(1)) / 5}", text.replace("period_s = 8.0", "period_s = 1.6")
    )
    fast.write_text(text, encoding="utf-8")
    motion = load_motion(fast)
    drawn = render(motion, tmp_path / "fast.gif", "iso", fps=20.0, size_px=(300, 300))
    over = [bool(row.any()) for row in drawn.at_limit]
    assert any(over) and not all(over)  # the case has both kinds of frame
    # every violation the exact check reports is in a red frame: the one whose time holds it
    for violation in check_limits(motion.curve(), motion.limits).violations:
        k = round((violation.t_s - motion.curve().start_s) * 20.0) % drawn.times_s.size
        assert drawn.at_limit[k, motion.joints.index(violation.joint)], violation
    reds = _red_pixels(Image.open(tmp_path / "fast.gif"))
    assert len(reds) == drawn.times_s.size
    for k, count in enumerate(reds):  # red exactly while a joint is at or over a limit
        assert (count > 0) == over[k], k


def test_a_limit_broken_only_between_two_frame_instants_is_red_in_the_frame_that_holds_it(tmp_path: Path) -> None:
    """The pan moves 20 deg between 0.3 s and 0.4 s (far beyond its 300 deg/s and 1500 deg/s^2)
    and stands still at every frame instant of a 2 fps preview (0, 0.5, 1.0, 1.5 s): sampling at
    the frames sees nothing, the frame whose time (0.25..0.75 s) holds the move is red."""
    from motionkit.preview import render

    spike = tmp_path / "spike.toml"
    keys = [(0.0, 0.0), (0.3, 0.0), (0.4, 20.0), (2.0, 20.0)]
    spike.write_text(
        '[motion]\nname = "spike"\n'
        f'robot = "{PROFILES / "pan-tilt" / "robot.toml"}"\nmethod = "monotone"\njoints = ["pan", "tilt"]\n'
        + "".join(f"\n[[keyframe]]\nt_s = {t}\npose_deg = [{pan}, 0.0]\n" for t, pan in keys),
        encoding="utf-8",
    )
    motion = load_motion(spike)
    curve, limits = motion.curve(), motion.limits
    drawn = render(motion, tmp_path / "spike.gif", "front", fps=2.0, size_px=(200, 200))
    assert drawn.times_s.tolist() == [0.0, 0.5, 1.0, 1.5]
    p, v, a = curve.evaluate(drawn.times_s, (0, 1, 2))  # at the instants: standing, inside every limit
    assert (np.abs(v) < 1e-9).all() and (np.abs(a) < 1e-9).all()
    assert ((p > limits.min_rad) & (p < limits.max_rad)).all()
    assert drawn.at_limit.tolist() == [[False, False], [True, False], [False, False], [False, False]]
    assert [count > 0 for count in _red_pixels(Image.open(tmp_path / "spike.gif"))] == [False, True, False, False]


def test_an_mp4_preview_holds_every_frame_and_draws_the_tips_where_they_are(tmp_path: Path) -> None:
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    from motionkit.preview import render

    motion = load_motion(BOW)
    out = tmp_path / "bow.mp4"
    drawn = render(motion, out, "side", fps=20.0, size_px=(320, 320))
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = reader.__next__()
    assert meta["size"] == (320, 320) and meta["fps"] == 20.0 and meta["codec"] == "h264"
    frames = [np.frombuffer(f, np.uint8).reshape(320, 320, 3).astype(int) for f in reader]
    assert len(frames) == drawn.times_s.size == round(motion.duration_s * 20.0)
    for k in (0, len(frames) // 2, len(frames) - 1):
        for x, y in drawn.tip_pixels[k]:  # lossy video: the nearest pixels are close to the tips' green
            near = frames[k][int(y) - 2 : int(y) + 3, int(x) - 2 : int(x) + 3].reshape(-1, 3)
            assert (np.abs(near - TIP).sum(axis=1) < 90).any(), (k, x, y)
    assert not list(tmp_path.glob(".*part"))  # the temporary file became bow.mp4


def test_show_without_a_display_is_one_line_and_exit_2(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    code, out, err = run(capsys, "preview", str(BOW), "--show")
    assert code == 2 and out == ""
    assert err.strip().count("\n") == 0 and "there is no display here (DISPLAY is not set)" in err


@pytest.mark.realtime
def test_show_plays_in_a_window_until_it_is_closed(tmp_path: Path) -> None:
    """A real window on a virtual X screen (Xvfb): it appears with the motion's name, what it
    shows moves, and pressing q (matplotlib's close key) ends the command with exit 0."""
    import shutil
    import subprocess
    import sys
    import time

    if not (shutil.which("Xvfb") and shutil.which("xdotool")):
        pytest.skip("needs Xvfb and xdotool (.ci/run installs them)")
    grab = pytest.importorskip("PIL.ImageGrab")
    with contextlib.ExitStack() as running:  # whatever was started is stopped, however the test ends
        screen = running.enter_context(
            subprocess.Popen(
                ["Xvfb", "-displayfd", "1", "-screen", "0", "800x700x24", "-nolisten", "tcp"],
                stdout=subprocess.PIPE,
                stderr=subprocess.DEVNULL,
                text=True,
            )
        )
        running.callback(screen.kill)
        assert screen.stdout is not None
        display = f":{screen.stdout.readline().strip()}"
        env = {**os.environ, "DISPLAY": display}
        # Xvfb names its display once it listens, which on a loaded machine can be before it takes
        # clients in (the suite beside two CPU burners once saw matplotlib call it headless): wait
        # until a client is served
        served = time.monotonic() + 60.0
        while subprocess.run(["xdotool", "getdisplaygeometry"], env=env, capture_output=True).returncode != 0:
            assert time.monotonic() < served, f"Xvfb on {display} took no client within 60 s"
            time.sleep(0.1)
        shown = running.enter_context(
            subprocess.Popen(
                [sys.executable, "-m", "motionkit", "preview", str(PROFILES / "hexapod" / "tripod.toml"), "--show"],
                env=env,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
            )
        )
        running.callback(shown.kill)

        def until(what: str, ready: Callable[[], Any], seconds: float = 60.0) -> Any:
            deadline = time.monotonic() + seconds
            while time.monotonic() < deadline:
                value = ready()
                if value is not None:
                    return value
                assert shown.poll() is None, shown.communicate()
                time.sleep(0.1)
            raise AssertionError(f"no {what} within {seconds} s")

        def window() -> str | None:
            found = subprocess.run(
                ["xdotool", "search", "--name", "motionkit preview: tripod"], env=env, capture_output=True, text=True
            )
            return found.stdout.split()[0] if found.stdout.strip() else None

        def picture() -> NDArray[np.int_]:
            return np.asarray(grab.grab(xdisplay=display).convert("RGB")).astype(int)

        wid = str(until("window", window))

        def drawn() -> NDArray[np.int_] | None:  # the window is mapped before it is first drawn
            seen = picture()
            return seen if (np.abs(seen - TIP).sum(axis=2) < 60).any() else None  # the feet's green

        first = until("feet drawn", drawn)
        until("movement", lambda: np.abs(picture() - first).max() > 0 or None)
        subprocess.run(["xdotool", "windowfocus", "--sync", wid, "key", "q"], env=env, check=True)
        _, err = shown.communicate(timeout=60)
        assert shown.returncode == 0, err
        assert re.fullmatch(r"window closed after \d+ frames\n", err), err


def test_bench_preview_renders_the_same_frames_three_ways(capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("imageio_ffmpeg")
    code, out, err = run(capsys, "bench", "preview", str(PROFILES / "pan-tilt" / "scan.toml"), "--fps", "5")
    assert code in (0, 1), err  # 1 only if the render was slower than the motion: not asserted here
    assert "scan: 8.00 s, 2 joints, 40 frames" in out
    rows = [line for line in out.splitlines() if line.startswith(("motionkit preview", "matplotlib"))]
    assert [row.split(",")[1].split()[0] for row in rows] == ["GIF", "GIF", "MP4"]
    assert re.search(r"target: our GIF in <= 1 x the motion's duration: (met|MISSED)", out)


def test_each_view_looks_from_the_side_it_is_named_for_and_is_not_mirrored() -> None:
    from motionkit.preview import VIEWS

    towards_viewer = {
        "front": [1.0, 0, 0],
        "side": [0, -1.0, 0],
        "top": [0, 0, 1.0],
        "iso": [3**-0.5, -(3**-0.5), 3**-0.5],
    }
    for name, axes in VIEWS.items():
        assert np.allclose(axes @ axes.T, np.eye(2))  # screen x and y: unit and square to each other
        assert np.allclose(np.cross(axes[0], axes[1]), towards_viewer[name]), name  # right-handed, from there


PREMIUM_MTN = SHARED_DATA / "mtn" / "bio_prm_humanoidtypea_en.mtn"
needs_premium = pytest.mark.skipif(
    not PREMIUM_MTN.exists() and not os.environ.get("CI"), reason="shared/data is not beside this checkout"
)


def premium_pose(page: str, step: int) -> dict[str, NDArray[np.float64]]:
    """Where every link of the Premium's URDF is in one step of a stock page of its RoboPlus
    file (read by the importer's own reader), torso frame, metres."""
    from motionkit.kinematics import forward_kinematics
    from motionkit.profiles import load_robot
    from motionkit.profiles.mtn import keyframes, parse_mtn

    robot, mtn = load_robot(BIOLOID), parse_mtn(PREMIUM_MTN)
    _, poses, _ = keyframes(next(p for p in mtn.pages if p.name == page), robot, mtn.enabled)
    names = {j.id: j.name for j in robot.joints}
    assert robot.urdf is not None
    return forward_kinematics(robot.urdf, {names[i]: np.radians(poses[step][k]) for k, i in enumerate(mtn.enabled)})


@needs_premium
def test_the_premiums_urdf_stands_its_stock_walk_ready_pose_on_two_level_soles() -> None:
    """The facts the Premium's URDF was drawn to (its comment says so), checked on the stock poses."""
    from motionkit.preview import VIEWS

    at = premium_pose("Walk Ready", 0)
    soles, toes = (at["r_sole"], at["l_sole"]), (at["r_toe"], at["l_toe"])
    assert abs(soles[0][2] - soles[1][2]) < 1e-3  # both feet at one height
    for sole, toe in zip(soles, toes, strict=True):
        assert np.degrees(np.arctan2(toe[2] - sole[2], toe[0] - sole[0])) == pytest.approx(10.0, abs=0.5)
        assert sole[2] < at["r_pelvis"][2] - 0.1  # under the hips, the knees bent
    for side in "rl":  # arms hang: hands below the shoulders, a little ahead of them
        assert at[f"{side}_hand"][2] < at[f"{side}_shoulder"][2] - 0.1
        assert at[f"{side}_hand"][0] > at[f"{side}_shoulder"][0]
    front = {side: float(at[f"{side}_hand"] @ VIEWS["front"][0]) for side in "rl"}
    assert front["r"] < front["l"]  # from the front, its right hand is on the viewer's left


@needs_premium
def test_the_premiums_urdf_does_what_the_stock_pages_are_named_for() -> None:
    scratch = premium_pose("Scratch head", 1)
    assert scratch["r_hand"][2] > scratch["head"][2] > scratch["l_hand"][2]  # the right hand up at the head
    apart, clap = premium_pose("Clapping", 0), premium_pose("Clapping", 1)
    assert np.linalg.norm(apart["r_hand"] - apart["l_hand"]) > 0.15  # hands apart, then together
    assert np.linalg.norm(clap["r_hand"] - clap["l_hand"]) < 0.02
    ready, shift, kick = premium_pose("Walk Ready", 0), premium_pose("L kick", 0), premium_pose("L kick", 2)
    assert abs(shift["r_sole"][1]) < abs(ready["r_sole"][1]) - 0.01  # the body over the right foot first
    assert abs(shift["r_sole"][2] - shift["l_sole"][2]) < 0.005  # both feet still down
    assert kick["l_sole"][2] > kick["r_sole"][2] + 0.1  # then the left foot up
    plank = premium_pose("Push up", 5)  # the push-up's last pose: legs straight
    thigh, shin = plank["r_shin"] - plank["r_thigh"], plank["r_ankle"] - plank["r_shin"]
    assert np.degrees(np.arccos(thigh @ shin / np.linalg.norm(thigh) / np.linalg.norm(shin))) < 10


def test_an_anchored_link_stays_put_and_the_rest_moves_around_it(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    """The Premium's Bow with its right toe held still: the torso bends down over the feet
    (the head drops), where with the torso held still (the default) the head never moves."""
    from motionkit.preview import render

    bow = load_motion(PROFILES / "bioloid" / "001-bow-retimed.toml")
    held = render(bow, tmp_path / "held.gif", "side", fps=10.0, anchor="r_toe")
    free = render(bow, tmp_path / "free.gif", "side", fps=10.0)
    toe, head = held.tips.index("r_toe"), held.tips.index("head")
    toes = np.array([frame[toe] for frame in held.tip_pixels])
    assert np.abs(toes - toes[0]).max() < 0.5  # the anchor holds its first frame's pixel
    heads = np.array([frame[head] for frame in held.tip_pixels])
    assert heads[:, 1].max() > heads[0, 1] + 100  # the head goes down (pixels from the top) in the bow
    still = np.array([frame[head] for frame in free.tip_pixels])
    assert np.abs(still - still[0]).max() < 0.5
    code, _, err = run(capsys, "preview", str(BOW), "--anchor", "foot", "-o", str(tmp_path / "x.gif"))
    assert code == 2 and "--anchor: the URDF has no link 'foot'; its links: torso" in err
    assert not (tmp_path / "x.gif").exists()


# ------------------------------------------------------------ tips drawn to their geometry


def test_a_tip_is_drawn_on_to_the_far_end_of_its_geometry(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The Poppy Humanoid's forearms, feet and head have no frame past their joint: drawn from
    their collision meshes (the URDF's visual meshes are not shipped), a forearm reaches 21 cm
    past the elbow. The OpenManipulator-X's gripper fingers' meshes are not here: the legend
    says so, and they are drawn to their frames."""
    from motionkit.kinematics import link_frames, link_points, load_urdf
    from motionkit.plot import pyplot
    from motionkit.preview import VIEWS, Stage
    from tests.public import PUBLIC, import_poppy
    from tests.test_by_name import write_motion

    poppy = PUBLIC / "poppy-humanoid"
    robot = import_poppy(capsys, tmp_path / "robot.toml")
    motion = load_motion(write_motion(tmp_path, robot, ["r_elbow_y"], [[0.0], [60.0], [0.0]]))
    description = load_urdf(poppy / "Poppy_Humanoid.URDF")
    plt = pyplot()
    stage = Stage(plt, motion, description, "front", 10.0, 1, (320, 320))
    assert set(stage.ends) == {"r_foot", "l_foot", "head", "l_forearm", "r_forearm"} and not stage.unseen
    points, source = link_points(description, poppy / "Poppy_Humanoid.URDF", "r_forearm")
    assert source == "collision" and points is not None
    reach = float(np.linalg.norm(points, axis=1).max())
    assert reach == pytest.approx(0.21, abs=0.01)
    frames = link_frames(description, {"r_elbow_y": motion.curve()(stage.times)[:, 0]})
    far = points[int(np.argmax(np.linalg.norm(points, axis=1)))]
    expected = (frames["r_forearm"] @ np.append(far, 1.0))[:, :3] @ VIEWS["front"].T
    np.testing.assert_allclose(stage.ends["r_forearm"], expected, atol=1e-12)
    assert "tips drawn to their geometry's far end: r_foot" in stage.legend.get_text()
    plt.close(stage.fig)

    omx = PUBLIC / "open-manipulator-x" / "open_manipulator_x.urdf"
    robot = tmp_path / "omx.toml"
    code, _, err = run(
        capsys, "import", "urdf", str(omx), "--model", "XM430-W350", "--ids", "11,12,13,14", "--out", str(robot)
    )
    assert code == 0, err
    motion = load_motion(write_motion(tmp_path, robot, ["joint1"], [[0.0], [30.0]], name="turn"))
    stage = Stage(plt, motion, load_urdf(omx), "iso", 10.0, 1, (320, 320))
    assert set(stage.ends) == {"end_effector_link"}  # a 1 cm box
    assert stage.unseen == [
        "gripper_left_link (its meshes are not found)",
        "gripper_right_link (its meshes are not found)",
    ]
    assert "no geometry to reach past them): gripper_left_link (its meshes are not found)" in stage.legend.get_text()
    plt.close(stage.fig)


def test_a_gif_longer_than_the_bound_is_refused_before_a_frame_is_drawn(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A GIF holds every frame until it is written (a long motion at 30 fps once grew to 3.9 GB):
    beyond 900 frames it is refused, with the number, before any drawing; an MP4 is streamed."""
    out = tmp_path / "long.gif"
    code, _, err = run(capsys, "preview", str(PROFILES / "hexapod" / "tripod.toml"), "-o", str(out), "--loops", "30")
    assert code == 2 and len(err.splitlines()) == 1, err
    assert "1,080 frames (36 s at 30 fps) are more than the 900 a GIF is written with" in err
    assert not out.exists()


def test_a_cartesian_keyframe_s_place_is_drawn_where_its_link_arrives(tmp_path: Path) -> None:
    """The arm's pick-and-place told in places: each keyframe's place drawn as a cross (its
    colour, in every frame), where the hand's frame is drawn when that keyframe is reached."""
    from motionkit.kinematics import link_frames
    from motionkit.preview import VIEWS, render

    motion = load_motion(PROFILES / "arm" / "pick-and-place-xyz.toml")
    out = tmp_path / "pick.gif"
    drawn = render(motion, out, "side", fps=10.0)
    assert [link for link, _, _ in drawn.targets] == ["hand"] * 8
    assert [t for _, t, _ in drawn.targets] == [1.5, 2.5, 3.2, 4.2, 6.0, 7.0, 7.7, 8.7]
    image = Image.open(out)
    image.seek(0)
    pixels = np.asarray(image.convert("RGB")).astype(int)
    cross = np.array([0x94, 0x67, 0xBD])
    for _, _, (x, y) in drawn.targets:
        near = pixels[int(y) - 3 : int(y) + 4, int(x) - 3 : int(x) + 4].reshape(-1, 3)
        assert (np.abs(near - cross).sum(axis=1) < 60).any(), (x, y)
    # where the hand is when each keyframe is reached, mapped to the screen as the drawing maps
    # every point (one scale, y down, one offset): the crosses sit there, within a pixel
    from motionkit.kinematics import load_urdf

    description = load_urdf(motion.robot.urdf)
    hands = np.array(
        [
            link_frames(description, dict(zip(motion.joints, pose, strict=True)))["hand"][0, :3, 3] @ VIEWS["side"].T
            for pose in motion.poses_rad[1:-1]
        ]
    )
    crosses = np.array([pixels_at for _, _, pixels_at in drawn.targets])
    design = np.column_stack([np.concatenate([hands[:, 0], -hands[:, 1]]), np.repeat(np.eye(2), len(hands), axis=0)])
    fit, *_ = np.linalg.lstsq(design, np.concatenate([crosses[:, 0], crosses[:, 1]]), rcond=None)
    assert fit[0] > 0 and np.abs(design @ fit - np.concatenate([crosses[:, 0], crosses[:, 1]])).max() < 1.0
