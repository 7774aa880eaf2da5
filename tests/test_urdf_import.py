"""``motionkit import urdf``: the Bioloid GP's URDF and motor map into a robot.toml, and bad
URDFs, maps and options refused in one line."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest

from motionkit.profiles import load_robot
from tests.clirun import run
from tests.paths import SHARED_DATA

GP = SHARED_DATA / "bioloidgp"
needs_data = pytest.mark.skipif(not GP.is_dir(), reason="shared/data is not beside this checkout")


def gp_import(capsys: pytest.CaptureFixture[str], tmp_path: Path, *extra: str) -> tuple[int, str, Path]:
    out = tmp_path / "robot.toml"
    args = ["import", "urdf", str(GP / "BioloidGP.URDF"), "--model", "AX-12A", "--out", str(out), *extra]
    code, _, err = run(capsys, *args)
    return code, err, out


@needs_data
def test_the_gp_urdf_and_motor_map_give_the_maps_joints_ids_directions_and_offsets(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    code, err, out = gp_import(capsys, tmp_path, "--motor-map", str(GP / "BioloidGPMotorMap.xml"), "--id-offset", "1")
    assert code == 0, err
    robot = load_robot(out)
    motors = ElementTree.parse(GP / "BioloidGPMotorMap.xml").getroot().findall("motor")
    assert [j.name for j in robot.joints] == [m.get("name") for m in motors]
    for joint, motor in zip(robot.joints, motors, strict=True):
        assert joint.id == int(motor.get("id", "")) + 1
        assert joint.direction == (-1 if motor.get("swap") == "1" else 1)
        # the map's joint is direction * servo + offset: with the servo at its centre, the joint is at offset
        assert float(joint.servo_rad(float(motor.get("offset", "0")))) == pytest.approx(0.0, abs=1e-12)
        assert joint.model.name == "AX-12A"
        # the URDF's +-2.1 rad, brought in only where the servo cannot reach it
        ends = (joint.model.min_rad, joint.model.max_rad)
        for value, given in ((joint.min_rad, -2.1), (joint.max_rad, 2.1)):
            servo = float(joint.servo_rad(value))
            assert ends[0] - 1e-9 <= servo <= ends[1] + 1e-9
            assert value == pytest.approx(given) or min(abs(servo - e) for e in ends) <= 1e-9
        assert math.degrees(joint.max_velocity_rad_s) == pytest.approx(
            0.85 * 59 * 6, rel=1e-3
        )  # the cap, under 12 rad/s
    assert robot.protocol == 1 and robot.urdf == (GP / "BioloidGP.URDF").resolve()


@needs_data
def test_ids_in_the_urdfs_order_instead_of_a_map(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    ids = ",".join(str(i) for i in range(1, 17))
    code, err, out = gp_import(capsys, tmp_path, "--ids", ids)
    assert code == 0, err
    assert [j.id for j in load_robot(out).joints] == list(range(1, 17))
    code, err, _ = gp_import(capsys, tmp_path, "--ids", "1,2,3")
    assert code == 2 and "--ids gives 3 ids for the URDF's 16 movable joints" in err


@needs_data
@pytest.mark.parametrize(
    ("urdf", "motor_map", "message"),
    [
        ("<robot><link name='a'/>", None, "not valid XML"),
        (None, "<robot><motor id='1' name='tail'/></robot>", "the motor map names joint 'tail', which the URDF lacks"),
        (None, "<robot><motor id='one' name='l_hip'/></robot>", "id, swap and offset must be numbers"),
        (None, "<robot></robot>", "no <motor> elements"),
        (None, "<robot><motor", "not valid XML"),
        (
            "<robot name='r'><link name='a'/><link name='b'/><joint name='j' type='revolute'>"
            "<parent link='a'/><child link='b'/><axis xyz='0 0 1'/></joint></robot>",
            None,
            "joint 'j' has no <limit lower upper>: a servo needs them",
        ),
    ],
)
def test_a_bad_urdf_or_motor_map_is_one_line_and_exit_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, urdf: str | None, motor_map: str | None, message: str
) -> None:
    source = GP / "BioloidGP.URDF"
    if urdf is not None:
        source = tmp_path / "bad.urdf"
        source.write_text(urdf, encoding="utf-8")
    mapping = GP / "BioloidGPMotorMap.xml"
    if motor_map is not None:
        mapping = tmp_path / "map.xml"
        mapping.write_text(motor_map, encoding="utf-8")
    elif urdf is not None:
        mapping = None  # type: ignore[assignment]
    out = tmp_path / "robot.toml"
    select = ["--motor-map", str(mapping)] if mapping is not None else ["--ids", "1"]
    code, _, err = run(capsys, "import", "urdf", str(source), "--model", "AX-12A", "--out", str(out), *select)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert message in err, err
    assert not out.exists()


def test_import_urdf_needs_a_map_or_ids_and_a_known_model(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    urdf = tmp_path / "r.urdf"
    urdf.write_text("<robot name='r'><link name='a'/></robot>", encoding="utf-8")
    code, _, err = run(capsys, "import", "urdf", str(urdf), "--model", "AX-12A", "--out", str(tmp_path / "x.toml"))
    assert code == 2 and "give one of --motor-map FILE.xml or --ids" in err
    code, _, err = run(
        capsys, "import", "urdf", str(urdf), "--model", "AX-99", "--ids", "1", "--out", str(tmp_path / "x.toml")
    )
    assert code == 2 and "unknown servo model 'AX-99'" in err
