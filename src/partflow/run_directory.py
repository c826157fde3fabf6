"""The run directory of ``partflow run cavity|step`` (:mod:`partflow.cli_mppm`): what it holds, and
how a run writes, resumes and replaces it without losing anything.

Layout of ``--out DIR``:

* ``checkpoint.npz`` - the newest checkpoint; ``checkpoint_previous.npz`` - the one before it (each
  replaced by a rename: :func:`partflow.io.save_checkpoint`). Both carry a SHA-256 checksum checked
  on load, the case, the settings and the code that computed each stretch of steps.
* ``mesh_NNNN.vtu`` (pressure mesh, cell data ``pressure`` and the cell-centre ``velocity``),
  ``particles_NNNN.vtu`` (one vertex per particle, point data ``velocity`` and ``speed``) and
  ``fields_NNNN.npz`` (the arrays, with case, settings, partflow version and provenance), ``NNNN``
  counting the outputs from 0: at t = 0, every ``--output-every`` time units, and at the end.
* ``run.pvd`` - the ParaView time series of every mesh (part 0) and particle file (part 1) with its
  time, rewritten (atomically) after each output: open it in ParaView to play the run.
* ``history.csv`` - one row per step (:data:`partflow.mppm.solver.HISTORY_COLUMNS`), written at the end
  and when the run is stopped.
* ``checkpoint_corrupt.npz`` - only after ``--resume-previous`` replaced a corrupt newest checkpoint.

On resume the series is cut back to the checkpoint's time: outputs written after it (by a run that
then died) are removed, so the series and the run agree.
"""

from __future__ import annotations

import os
import re
from dataclasses import asdict
from pathlib import Path

import numpy as np

from partflow.io import atomic_write_bytes, save_checkpoint
from partflow.mppm.controller import previous_checkpoint
from partflow.mppm.solver import State, Stepper
from partflow.provenance import code_provenance
from partflow.vtk_files import read_pvd, write_mesh_vtu, write_particles_vtu, write_pvd

CHECKPOINT = "checkpoint.npz"
PREVIOUS = previous_checkpoint(CHECKPOINT).name
CORRUPT = "checkpoint_corrupt.npz"
SERIES = "run.pvd"
HISTORY = "history.csv"
MESH_PART, PARTICLE_PART = 0, 1
_NUMBERED = re.compile(r"^(mesh|particles|fields)_(\d{4})\.(vtu|vtk|npz)$")


def _index(name: str) -> int | None:
    match = _NUMBERED.match(Path(name).name)
    return int(match.group(2)) if match else None


class RunDirectory:
    """The files of one run in ``path`` (see the module docstring)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.checkpoint = self.path / CHECKPOINT
        self.previous = self.path / PREVIOUS
        self.series = self.path / SERIES

    def _numbered(self) -> list[Path]:
        return sorted(p for p in self.path.glob("*_[0-9][0-9][0-9][0-9].*") if _index(p.name) is not None)

    def run_files(self) -> list[Path]:
        """The files of a run already here: checkpoints first, then outputs, series and history."""
        if not self.path.is_dir():
            return []
        named = [self.path / name for name in (CHECKPOINT, PREVIOUS, CORRUPT)] + self._numbered() + [
            self.series, self.path / HISTORY]
        return [p for p in named if p.is_file()]

    def clear(self) -> None:
        """Remove the run files (``--overwrite``); other files in the directory stay."""
        for path in self.run_files():
            path.unlink(missing_ok=True)

    def take_previous(self) -> bool:
        """Keep a corrupt newest checkpoint as ``checkpoint_corrupt.npz`` (True; False where there was
        none) and make the previous one the newest (a copy: ``checkpoint_previous.npz`` stays until the
        next checkpoint rotates it)."""
        kept = self.checkpoint.is_file()
        if kept:
            os.replace(self.checkpoint, self.path / CORRUPT)
        atomic_write_bytes(self.checkpoint, self.previous.read_bytes())
        return kept

    def cut_series(self, time: float) -> int:
        """Drop the outputs later than ``time`` (files and series entries) and the files of an output
        cut short (numbered beyond the series' last); return the index of the next output. A
        directory without a series (written before there was one) keeps its files."""
        if self.series.is_file():
            entries = read_pvd(self.series)
            kept = [entry for entry in entries if entry[0] <= time * (1.0 + 1e-12) + 1e-12]
            last = max((i for i in (_index(name) for _, _, name in kept) if i is not None), default=-1)
            for path in self._numbered():
                if (_index(path.name) or 0) > last:
                    path.unlink()
            if kept != entries:
                write_pvd(self.series, kept)
        left = [i for i in (_index(p.name) for p in self._numbered()) if i is not None]
        return max(left, default=-1) + 1

    def last_output_time(self) -> float:
        """The time of the latest output in the series (-inf without one)."""
        return max((entry[0] for entry in read_pvd(self.series)), default=-np.inf)

    def write_output(self, stepper: Stepper, state: State, index: int, meta: dict[str, object]) -> None:
        """Output ``index`` of ``state``: ``fields_NNNN.npz`` (with ``meta``, the partflow version and the
        provenance), then the mesh and particle ``.vtu`` files, then the series that lists them."""
        mesh = stepper.problem.mesh
        tag = f"{index:04d}"
        save_checkpoint(self.path / f"fields_{tag}.npz",
                        {"positions": state.positions, "velocities": state.velocities, "u_face": state.u_face,
                         "v_face": state.v_face, "pressure": state.pressure},
                        {"time": state.time, "step": state.step, **meta, "settings": asdict(stepper.settings),
                         "provenance": state.provenance, "written_by": code_provenance()})
        centre_velocity = np.stack([0.5 * (state.u_face[1:] + state.u_face[:-1]),
                                    0.5 * (state.v_face[:, 1:] + state.v_face[:, :-1])], axis=-1)
        write_mesh_vtu(self.path / f"mesh_{tag}.vtu", mesh.lower, (mesh.dx, mesh.dy), (mesh.nx, mesh.ny),
                       {"pressure": state.pressure, "velocity": centre_velocity}, time=state.time)
        speed = np.hypot(state.velocities[:, 0], state.velocities[:, 1])
        write_particles_vtu(self.path / f"particles_{tag}.vtu", state.positions,
                            {"velocity": state.velocities, "speed": speed}, time=state.time)
        entries = [entry for entry in read_pvd(self.series) if _index(entry[2]) != index]
        write_pvd(self.series, entries + [(state.time, MESH_PART, f"mesh_{tag}.vtu"),
                                          (state.time, PARTICLE_PART, f"particles_{tag}.vtu")])
