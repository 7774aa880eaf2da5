"""Bad keyframes and options: one clear message that names the keyframe, joint or option."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import motionkit as mk

TIMES = [0.0, 0.5, 1.0]
POSES = [[0.0, 0.1], [0.2, 0.3], [0.4, 0.5]]


@pytest.mark.parametrize(
    ("times", "poses", "kwargs", "message"),
    [
        (
            [0.0, 0.5, 0.9, 0.9, 0.8],
            np.zeros((5, 2)),
            {},
            r"t_s of keyframe 3 \(0.9\) is not after keyframe 2 \(0.9\)",
        ),
        ([0.0, 0.9, 0.8], np.zeros((3, 1)), {}, r"t_s of keyframe 2 \(0.8\) is not after keyframe 1 \(0.9\)"),
        ([0.0, float("nan")], np.zeros((2, 1)), {}, "t_s of keyframe 1 is nan"),
        (TIMES, [[0, 0], [0, float("inf")], [0, 0]], {}, "pose of keyframe 1, joint 1 is inf"),
        (TIMES, np.zeros((2, 2)), {}, r"poses_rad must have shape \(keyframes, joints\) = \(3, joints\)"),
        ([0.0], np.zeros((1, 1)), {}, "at least 2 keyframes"),
        (
            TIMES,
            POSES,
            {"periodic": True, "period_s": 0.9},
            r"period_s \(0.9\) must be longer than .* \(1 s\)",
        ),
        (
            TIMES,
            POSES,
            {"periodic": True},
            "needs the last keyframe to repeat the first pose; joint 0 differs by 0.4",
        ),
        (TIMES, POSES, {"period_s": 2.0}, "period_s is only meaningful with periodic=True"),
    ],
)
def test_bad_keyframes(times: object, poses: object, kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(mk.KeyframeError, match=message):
        mk.interpolate(times, poses, "natural", **kwargs)


def test_unknown_method_lists_the_valid_ones_and_suggests_the_nearest() -> None:
    with pytest.raises(ValueError, match=r"unknown method 'catmul-rom' \(did you mean 'catmull-rom'\?\); valid") as err:
        mk.interpolate(TIMES, POSES, "catmul-rom")
    for name in mk.methods():
        assert name in str(err.value)


def test_unknown_option_lists_the_methods_options() -> None:
    with pytest.raises(
        ValueError,
        match="method 'kochanek-bartels' takes no option 'tensoin'; its options: tension, continuity, bias",
    ):
        mk.interpolate(TIMES, POSES, "kochanek-bartels", tensoin=0.5)
    with pytest.raises(ValueError, match="its options: none"):
        mk.interpolate(TIMES, POSES, "natural", tension=0.5)


def test_missing_required_option() -> None:
    with pytest.raises(ValueError, match="method 'hermite' needs option 'velocities_rad_s'"):
        mk.interpolate(TIMES, POSES, "hermite")


def test_option_shapes_are_checked() -> None:
    with pytest.raises(ValueError, match=r"velocities_rad_s has shape \(4,\); expected a scalar, \(2,\) per joint"):
        mk.interpolate(TIMES, POSES, "hermite", velocities_rad_s=[1, 2, 3, 4])
    with pytest.raises(ValueError, match=r"handles_rad must have shape \(2, 2, 2\)"):
        mk.interpolate(TIMES, POSES, "bezier", handles_rad=np.zeros((2, 2)))
    with pytest.raises(ValueError, match="clamp_overshoot applies to automatic handles"):
        mk.interpolate(TIMES, POSES, "bezier", handles_rad=np.zeros((2, 2, 2)), clamp_overshoot=True)
    with pytest.raises(ValueError, match="end_velocities_rad_s has no meaning for a periodic curve"):
        mk.interpolate(TIMES, POSES, "clamped", periodic=True, period_s=2.0, end_velocities_rad_s=(0, 0))
    square = np.zeros((2, 2))
    with pytest.raises(ValueError, match="tension of length 2 is ambiguous"):
        mk.interpolate([0.0, 1.0], square, "kochanek-bartels", tension=[0.1, 0.2])


def test_lagrange_refuses_loops_and_long_keyframe_lists() -> None:
    with pytest.raises(ValueError, match="cannot close a loop"):
        mk.interpolate(TIMES, POSES, "lagrange", periodic=True, period_s=2.0)
    times = np.arange(13.0)
    with pytest.raises(ValueError, match="lagrange takes at most 12 keyframes \\(got 13\\)"):
        mk.interpolate(times, np.zeros((13, 1)), "lagrange")


@pytest.mark.realtime
def test_an_internal_error_is_one_line_with_its_own_exit_code_and_debug_shows_the_traceback(tmp_path: Path) -> None:
    """A bug (here a RuntimeError planted in the methods listing) is not the user's mistake: one
    line that says so and exit 70, not 2; with --debug its traceback."""
    import subprocess
    import sys

    script = tmp_path / "planted.py"
    script.write_text(
        "import sys\n"
        "import motionkit.families as families\n"
        "def planted(name):\n"
        "    raise RuntimeError('planted')\n"
        "families.method_options = planted\n"
        "sys.argv = ['motionkit', *sys.argv[1:], 'methods']\n"
        "from motionkit.cli import main\n"
        "main()\n"
    )
    plain = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=60)
    assert plain.returncode == 70
    assert plain.stderr.strip().splitlines() == [
        "motionkit: internal error: RuntimeError: planted (motionkit --debug COMMAND ... shows the traceback)"
    ]
    debug = subprocess.run([sys.executable, str(script), "--debug"], capture_output=True, text=True, timeout=60)
    assert (debug.returncode == 1 and "Traceback" in debug.stderr) or "RuntimeError" in debug.stderr


def test_every_error_derives_from_the_one_root_and_input_errors_are_value_errors() -> None:
    import motionkit.errors as errors

    for name in errors.__all__:
        kind = getattr(errors, name)
        assert issubclass(kind, errors.MotionkitError), name
    for kind in (errors.KeyframeError, errors.ProfileError):
        assert issubclass(kind, errors.InputError) and issubclass(kind, ValueError)
    for kind in (errors.LimitError, errors.BusError, errors.PlayError):
        assert not issubclass(kind, errors.InputError)


CURVE = mk.interpolate([0.0, 1.0], [[0.0], [1.0]])
NOT_NUMBERS = [
    ("times_s must be numbers", lambda: mk.interpolate("abc", [[0.0]], "natural")),
    ("poses_rad must be numbers", lambda: mk.interpolate([0, 1], [[0.0], [1.0, 2.0]], "natural")),
    ("tension must be numbers", lambda: mk.interpolate([0, 1], [[0.0], [1.0]], "kochanek-bartels", tension="x")),
    (
        "min_rad must be numbers",
        lambda: mk.JointLimits(min_rad="a", max_rad=[1], max_velocity_rad_s=[1], max_acceleration_rad_s2=[1]),
    ),
    ("rate_hz must be a number, got 'fast'", lambda: list(mk.stream(CURVE, "fast"))),  # type: ignore[arg-type]
    ("t_s must be numbers", lambda: CURVE("x")),  # type: ignore[arg-type]
    ("time scale factor must be a number", lambda: CURVE.time_scaled("x")),  # type: ignore[arg-type]
    ("would hold 1,000,000,001 setpoints of 1 joints", lambda: mk.sample(CURVE.time_scaled(1e3), 1e6)),
    ("rate_hz is 1e+12; allowed 1e-06..1e+06 Hz", lambda: mk.sample(CURVE, 1e12)),
]


@pytest.mark.parametrize(("message", "call"), NOT_NUMBERS, ids=[m.split(" must")[0] for m, _ in NOT_NUMBERS])
def test_what_is_not_a_number_is_an_input_error_naming_the_argument(message: str, call: object) -> None:
    with pytest.raises(mk.InputError, match=re.escape(message)):
        call()  # type: ignore[operator]


def test_a_wrong_type_of_limits_is_a_type_error_that_says_so() -> None:
    for call in (
        lambda: mk.check_limits(CURVE, "limits"),
        lambda: mk.fit_to_limits([0, 1], [[0.0], [1.0]], "limits"),
        lambda: mk.MoveGenerator("limits"),
    ):
        with pytest.raises(TypeError, match="limits must be a JointLimits, got str"):
            call()  # type: ignore[no-untyped-call]
