"""The reference tables shipped with partflow (package data of :data:`REFERENCE_PACKAGE`, the
checkout's ``reference_data/``), read through ``importlib.resources`` so a wheel reads its own copy.

* :func:`read_reference` - one table and its ``#`` citation header.
* :func:`ghia` - Ghia, Ghia & Shin (1982), Tables I and II: ``u`` on the vertical centreline
  ``x = 0.5`` and ``v`` on the horizontal centreline ``y = 0.5`` of the lid-driven cavity (seed
  slides "Cavity flow"), with the entries flagged in ``ghia1982_flagged_entries.csv`` left out
  (those marked "exclude" or "probably wrong") or marked (the others); wall points are left out.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from importlib import resources

import numpy as np
import pandas as pd

from partflow.errors import InvalidArgumentError

#: The package whose data files are the reference tables (the checkout's ``reference_data/``).
REFERENCE_PACKAGE = "partflow.reference_data"
GHIA_U = "ghia1982_table1_u_vertical_centerline.csv"
GHIA_V = "ghia1982_table2_v_horizontal_centerline.csv"


def read_reference(filename: str) -> tuple[pd.DataFrame, list[str]]:
    """Read ``reference_data/<filename>``; return the table and its ``#`` comment header lines."""
    text = resources.files(REFERENCE_PACKAGE).joinpath(filename).read_text(encoding="utf-8")
    header = [line for line in text.splitlines() if line.startswith("#")]
    return pd.read_csv(io.StringIO(text), comment="#"), header


@dataclass(frozen=True)
class GhiaProfile:
    """Ghia points of one Re on one centreline: coordinates as printed (four decimals), values, kept
    mask, dagger marks, and the exact coordinates ``(pt - 1)/128`` of Ghia's 129-point grid."""

    coord: np.ndarray
    value: np.ndarray
    keep: np.ndarray
    marked: np.ndarray
    grid: np.ndarray


def ghia_reynolds() -> tuple[int, ...]:
    """The Reynolds numbers Ghia et al. tabulate (the ``u_Re*`` columns of Table I)."""
    frame, _ = read_reference(GHIA_U)
    return tuple(int(name[4:]) for name in frame.columns if name.startswith("u_Re"))


def ghia(reynolds: int) -> tuple[GhiaProfile, GhiaProfile]:
    """``(u on x = 0.5 at y, v on y = 0.5 at x)`` at ``reynolds`` with the exclusions of the module docstring."""
    if reynolds not in ghia_reynolds():
        raise InvalidArgumentError(f"reynolds = {reynolds!r}: Ghia et al. tabulate Re = "
                                   f"{', '.join(map(str, ghia_reynolds()))}")
    flags, _ = read_reference("ghia1982_flagged_entries.csv")
    out = []
    for table, name, column in (("I", GHIA_U, "y"), ("II", GHIA_V, "x")):
        frame, _ = read_reference(name)
        coord = frame[column].to_numpy(float)
        value = frame[f"{'u' if table == 'I' else 'v'}_Re{reynolds}"].to_numpy(float)
        keep = (coord > 0.0) & (coord < 1.0)
        marked = np.zeros_like(keep)
        for row in flags[(flags.table == table) & (flags.Re == reynolds)].itertuples():
            hit = np.isclose(coord, row.coord)
            issue = row.issue.lower()
            if "exclude" in issue or "probably wrong" in issue:
                keep &= ~hit
            else:
                marked |= hit
        out.append(GhiaProfile(coord, value, keep, marked, (frame["pt"].to_numpy(float) - 1.0) / 128.0))
    return out[0], out[1]
