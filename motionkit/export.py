"""Sampled curves to CSV or NPZ, in degrees: ``t_s`` then ``<joint>_deg`` per joint."""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from motionkit.errors import InputError
from motionkit.files import replace
from motionkit.stream import Samples


def columns(joints: Sequence[str], derivatives: bool) -> list[str]:
    """Column names of an export: ``t_s``, then degrees (and deg/s, deg/s² with ``derivatives``) per joint."""
    names = ["t_s", *(f"{j}_deg" for j in joints)]
    if derivatives:
        names += [f"{j}_deg_s" for j in joints] + [f"{j}_deg_s2" for j in joints]
    return names


def table(samples: Samples, derivatives: bool) -> np.ndarray:
    """The samples as one array, in degrees, one column per name of :func:`columns`."""
    parts = [samples.t_s[:, None], np.degrees(samples.positions_rad)]
    if derivatives:
        parts += [np.degrees(samples.velocities_rad_s), np.degrees(samples.accelerations_rad_s2)]
    return np.hstack(parts)


def finite_table(samples: Samples, derivatives: bool) -> np.ndarray:
    """:func:`table`, refused (InputError) if anything in it is not finite: nothing unproven is exported."""
    data = table(samples, derivatives)
    if not np.isfinite(data).all():
        raise InputError("the sampled motion holds numbers that are not finite; nothing was written")
    return data


def to_csv(samples: Samples, joints: Sequence[str], derivatives: bool) -> str:
    """The samples as CSV text, with a header row (every number finite, see :func:`finite_table`)."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(columns(joints, derivatives))
    for row in finite_table(samples, derivatives):
        writer.writerow([f"{row[0]:.9g}", *(f"{v:.9g}" for v in row[1:])])
    return out.getvalue()


def write(samples: Samples, joints: Sequence[str], path: Path, derivatives: bool) -> None:
    """CSV or NPZ by the file's suffix, in any case (NPZ holds one array per column, named as in
    the CSV), written whole or not at all (:func:`motionkit.files.replace`); the file is read back
    before it takes the name."""
    names = columns(joints, derivatives)
    if path.suffix.lower() == ".npz":
        data = finite_table(samples, derivatives)
        with replace(path) as temporary:
            with temporary.open("wb") as out:  # a file, not a name: numpy would append ".npz" to "o.NPZ"
                arrays: dict[str, Any] = {name: data[:, k] for k, name in enumerate(names)}
                np.savez(out, **arrays)
            with np.load(temporary, allow_pickle=False) as back:
                if list(back.files) != names or not all(
                    np.array_equal(back[n], data[:, k]) for k, n in enumerate(names)
                ):
                    raise InputError(f"{path}: the file written does not read back as written")
    else:
        text = to_csv(samples, joints, derivatives)
        with replace(path) as temporary:
            temporary.write_text(text, encoding="utf-8")
            if temporary.read_text(encoding="utf-8") != text:
                raise InputError(f"{path}: the file written does not read back as written")
