"""What ``motionkit check`` and ``motionkit info`` print: one structure, as text or JSON.

Reports are in degrees and seconds, like the files.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from motionkit.continuity import continuity_report
from motionkit.limits import UNITS_DEG, LimitReport, Violation, check_limits
from motionkit.profiles import AnyMotion, LayeredMotion, Motion, Robot, SequenceMotion


def _deg(value: float) -> float:
    """Degrees for a report (an unbounded value stays infinite; :func:`json_ready` says so in JSON)."""
    return float(np.degrees(value))


def json_ready(document: Any) -> Any:
    """``document`` as strict JSON takes it: a value that is not finite (an unbounded
    acceleration, a margin of minus infinity) becomes null, and the table holding it lists the
    key in ``"unbounded"`` (or ``"undefined"`` for NaN)."""
    if isinstance(document, list):
        return [json_ready(item) for item in document]
    if not isinstance(document, dict):
        return document
    out: dict[str, Any] = {}
    unbounded: list[str] = []
    undefined: list[str] = []
    for key, value in document.items():
        if isinstance(value, float) and not math.isfinite(value):
            (undefined if math.isnan(value) else unbounded).append(key)
            out[key] = None
        else:
            out[key] = json_ready(value)
    if unbounded:
        out["unbounded"] = unbounded
    if undefined:
        out["undefined"] = undefined
    return out


def check_document(motion: AnyMotion) -> dict[str, Any]:
    """Everything ``check`` reports, as plain data (for ``--json`` and for the text)."""
    curve = motion.curve()
    limits = motion.limits
    report: LimitReport = check_limits(curve, limits)
    continuity = continuity_report(curve)
    joints = []
    for j, name in enumerate(motion.joints):
        entry: dict[str, Any] = {
            "name": name,
            "min_position_deg": _deg(report.min_position_rad[j]),
            "max_position_deg": _deg(report.max_position_rad[j]),
            "max_abs_velocity_deg_s": _deg(report.max_abs_velocity_rad_s[j]),
            "max_abs_acceleration_deg_s2": _deg(report.max_abs_acceleration_rad_s2[j]),
            "max_abs_jerk_deg_s3": _deg(report.max_abs_jerk_rad_s3[j]),
            "limits": {
                "min_deg": _deg(limits.min_rad[j]),
                "max_deg": _deg(limits.max_rad[j]),
                "max_velocity_deg_s": _deg(limits.max_velocity_rad_s[j]),
                "max_acceleration_deg_s2": _deg(limits.max_acceleration_rad_s2[j]),
            },
            # how much of each limit is left, as a fraction of it (negative: broken)
            "margins": {
                "position": float(
                    min(
                        report.min_position_rad[j] - limits.min_rad[j],
                        limits.max_rad[j] - report.max_position_rad[j],
                    )
                    / (limits.max_rad[j] - limits.min_rad[j])
                ),
                "velocity": float(1 - report.max_abs_velocity_rad_s[j] / limits.max_velocity_rad_s[j]),
                "acceleration": float(1 - report.max_abs_acceleration_rad_s2[j] / limits.max_acceleration_rad_s2[j]),
            },
        }
        if limits.max_jerk_rad_s3 is not None:
            entry["limits"]["max_jerk_deg_s3"] = _deg(limits.max_jerk_rad_s3[j])
            entry["margins"]["jerk"] = float(1 - report.max_abs_jerk_rad_s3[j] / limits.max_jerk_rad_s3[j])
        joints.append(entry)
    return {
        "file": str(motion.path),
        "name": motion.name,
        "robot": str(motion.robot.path),
        "method": motion.method
        if isinstance(motion, Motion)
        else ("sequence" if isinstance(motion, SequenceMotion) else "layered"),
        "loop": motion.loop,
        "duration_s": curve.duration_s,
        "ok": report.ok,
        "joints": joints,
        # the robot's joints the motion does not name: playing it, they hold their present target
        "held_joints": [n for n in motion.robot.names if n not in motion.joints],
        "violations": [violation_entry(v) for v in report.violations],
        "continuity": [
            {
                "t_s": float(t),
                "class": continuity.label(k),
                "seam": bool(curve.periodic and k == len(continuity.knots_s) - 1),
            }
            for k, t in enumerate(continuity.knots_s)
        ],
        "continuity_class": continuity.label(),
        # a layered motion: the first of its layers whose addition breaks a limit (None: none, or
        # the base itself), found by checking the base, then each layer added in turn
        "breaking_layer": _breaking_layer(motion) if not report.ok else None,
    }


def _breaking_layer(motion: AnyMotion) -> str | None:
    if not isinstance(motion, LayeredMotion) or motion.timing is not None:
        return None  # (a retimed composition is checked whole)
    layered = motion.layer_report()
    return None if layered.breaking is None else layered.name


def _fmt(value: float | str, digits: int = 1) -> str:
    if isinstance(value, str):
        return value
    return ("-inf" if value < 0 else "inf") if math.isinf(value) else f"{value:.{digits}f}"


def render_check(doc: dict[str, Any]) -> str:
    """``motionkit check``'s report in words: continuity per knot and the exact limit check per joint."""
    kind = f"loop of {doc['duration_s']:g} s" if doc["loop"] else f"{doc['duration_s']:g} s"
    lines = [f"{doc['file']}: {doc['name']!r}, {len(doc['joints'])} joints, {doc['method']}, {kind}"]
    knots = doc["continuity"]
    classes = sorted({k["class"] for k in knots})
    if len(classes) <= 1:
        where = f"at all {len(knots)} knots" + (" (seam included)" if doc["loop"] else "")
        lines.append(f"continuity: {doc['continuity_class']} {where}")
    else:
        lines.append(f"continuity: {doc['continuity_class']} overall; knots below C2:")
        lines += [
            f"  t={k['t_s']:.4f} s  {k['class']}{'  (seam)' if k['seam'] else ''}" for k in knots if k["class"] != "C2"
        ]
    head = ("joint", "min", "max", "|v| max", "limit", "margin", "|a| max", "limit", "margin")
    lines.append("{:18} {:>8} {:>8}  {:>8} {:>6} {:>6}  {:>9} {:>7} {:>6}".format(*head))
    for j in doc["joints"]:
        lim, mar = j["limits"], j["margins"]
        lines.append(
            f"{j['name']:18} {_fmt(j['min_position_deg']):>8} {_fmt(j['max_position_deg']):>8}  "
            f"{_fmt(j['max_abs_velocity_deg_s']):>8} {_fmt(lim['max_velocity_deg_s'], 0):>6} {mar['velocity']:>6.0%}  "
            f"{_fmt(j['max_abs_acceleration_deg_s2']):>9} {_fmt(lim['max_acceleration_deg_s2'], 0):>7} "
            f"{mar['acceleration']:>6.0%}"
        )
    lines.append("(degrees, deg/s, deg/s^2; exact extremes over continuous time, not samples)")
    if doc["held_joints"]:
        names = ", ".join(doc["held_joints"])
        lines.append(f"holds {names} (the motion does not name {'it' if len(doc['held_joints']) == 1 else 'them'})")
    if doc["ok"]:
        lines.append("OK: every joint stays within its position, velocity and acceleration limits")
    else:
        lines.append(f"LIMITS VIOLATED ({len(doc['violations'])}):")
        lines += [f"  {render_violation(v)}" for v in doc["violations"]]
        if doc.get("breaking_layer") == "the base":
            lines.append("the base motion breaks a limit already, before any layer")
        elif doc.get("breaking_layer"):
            lines.append(
                f"the first layer that breaks a limit: {doc['breaking_layer']} (the base, then each layer "
                "added in turn, checked exactly)"
            )
    return "\n".join(lines)


def violation_entry(v: Violation) -> dict[str, Any]:
    """A breach as a check document lists it: the file's joint name, degrees and its unit."""
    return {
        "joint": v.joint,
        "quantity": v.quantity,
        "t_s": v.t_s,
        "value": _deg(v.value),
        "limit": _deg(v.limit),
        "unit": UNITS_DEG[v.quantity],
    }


def violation_words(v: Violation) -> str:
    """A breach in the user's words (degrees, as ``check`` says it), e.g. ``pan: velocity 47.0
    deg/s at t=4.0000 s, limit 30.0``."""
    return render_violation(violation_entry(v))


def render_violation(v: dict[str, Any]) -> str:
    """One entry of a check document's ``violations``, in words."""
    where = f"at t={v['t_s']:.4f} s, limit {_fmt(v['limit'])}"
    return f"{v['joint']}: {v['quantity']} {_fmt(v['value'])} {v['unit']} {where}"


def render_robot(robot: Robot) -> str:
    """``motionkit info``'s words for a robot: its bus or buses and each joint's servo, mounting and limits."""
    several = len(robot.buses) > 1

    def where(protocol: int, baud: int, port: str | None) -> str:
        return f"Protocol {protocol}.0 at {baud} baud" + (f" on {port}" if port else "")

    if several:
        lines = [f"{robot.path}: robot {robot.name!r}, {len(robot.joints)} joints on {len(robot.buses)} buses"]
        lines += [
            f"  bus {b.name}: {len(robot.bus_indices(b.name))} joints, {where(b.protocol, b.baud, b.port)}"
            for b in robot.buses
        ]
    else:
        bus = robot.bus
        lines = [
            f"{robot.path}: robot {robot.name!r}, {len(robot.joints)} joints, {where(bus.protocol, bus.baud, bus.port)}"
        ]
    column = f" {'bus':10}" if several else ""
    lines.append(
        f"{'joint':18}{column} {'id':>3} {'model':12} {'min':>8} {'max':>8} {'v max':>7} {'a max':>7} "
        f"{'offset':>7} {'dir':>4}"
    )
    for j in robot.joints:
        bus_cell = f" {j.bus:10}" if several else ""
        lines.append(
            f"{j.name:18}{bus_cell} {j.id:>3} {j.model.name:12} {math.degrees(j.min_rad):>8.1f} "
            f"{math.degrees(j.max_rad):>8.1f} {math.degrees(j.max_velocity_rad_s):>7.0f} "
            f"{math.degrees(j.max_acceleration_rad_s2):>7.0f} {math.degrees(j.offset_rad):>7.1f} {j.direction:>4}"
        )
    lines.append("(degrees, deg/s, deg/s^2)")
    return "\n".join(lines)


def render_motion(motion: AnyMotion) -> str:
    """``motionkit info``'s words for a motion: its method, duration and joints."""
    curve = motion.curve()
    lines = [f"{motion.path}: motion {motion.name!r} for robot {motion.robot.name!r} ({motion.robot.path})"]
    if isinstance(motion, Motion):
        shape = f"loop, period {motion.period_s:g} s" if motion.loop else f"{curve.duration_s:g} s, rest to rest"
        lines.append(f"method {motion.method}, {motion.times_s.size} keyframes, {shape}")
    elif isinstance(motion, LayeredMotion):
        lines.append(f"base {motion.base.path.name} with {len(motion.layers)} layer(s), {curve.duration_s:.3f} s:")
        for layer in motion.layers:
            mask = f" on {', '.join(layer.mask)}" if layer.mask else ""
            lines.append(f"  {layer.name}: {layer.mode}{mask}, weight {layer.weight:g}, from {layer.offset_s:g} s")
    else:
        lines.append(f"sequence of {len(motion.parts)} parts, {curve.duration_s:.3f} s in all:")
        for part in motion.parts:
            transition = f", transition {part.transition_s:g} s" if part.transition_s else ""
            lines.append(f"  {part.motion.path.name} x{part.loops}{transition}")
    lines.append(f"joints ({len(motion.joints)}): {', '.join(motion.joints)}")
    lines.append(f"continuity {continuity_report(curve).label()}, {curve.segments} segments of order {curve.order}")
    return "\n".join(lines)
