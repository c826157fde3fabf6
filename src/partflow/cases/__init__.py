"""The case layer, above the methods: the registry of the MPPM cases (this module) and the 1-D cases
that run the CPM beside the finite-volume baselines (``partflow.cases.cpm_*``: scalar laws, shock tubes,
smooth systems, water hammer, shock interactions, LWR traffic and its junctions, and their figures).

The registry: each MPPM case, its parameters and settings, read by the command line.

A :class:`CaseSpec` names a case (``cavity``, ``step``), the frozen-by-validation dataclass of its
physical parameters, the MPPM :class:`~partflow.mppm.solver.Settings`, and the user-facing
:class:`Parameter` list: each maps a command-line flag to one field of the case or of the settings.
Types, defaults and allowed values come from those dataclasses (and their checks), so a flag's
choices are written once: ``partflow run CASE`` is generated from the registry
(:mod:`partflow.cli_mppm`). A run's checkpoint holds the case's fields and the settings, which
:func:`partflow.mppm.controller.run_resumable` compares (with the code that computed each stretch of
steps) before it reuses a stored run.
"""

from __future__ import annotations

import dataclasses
import typing
from collections.abc import Callable
from dataclasses import dataclass

from partflow.errors import InvalidArgumentError
from partflow.mppm import cavity, step
from partflow.mppm.interpolation import INTERPOLATIONS
from partflow.mppm.solver import SCHEMES, Settings, State, Stepper
from partflow.operators import METHODS


@dataclass(frozen=True)
class Parameter:
    """A command-line flag (``--re``) for the field ``field`` of the case (``owner="case"``) or of the
    settings (``owner="settings"``); ``default`` only where the field has none (the Reynolds number)."""

    flag: str
    field: str
    owner: str
    help: str
    choices: tuple[str, ...] | None = None
    default: object = None


@dataclass(frozen=True)
class CaseSpec:
    """One registered case (see the module docstring)."""

    name: str
    title: str
    case_type: type
    setup: Callable[[typing.Any, Settings], tuple[Stepper, State]]
    problem: Callable[[typing.Any], typing.Any]
    parameters: tuple[Parameter, ...]

    def field_type(self, parameter: Parameter) -> type:
        """The Python type of ``parameter``'s field (``float | None`` gives float)."""
        owner = self.case_type if parameter.owner == "case" else Settings
        hint = typing.get_type_hints(owner)[parameter.field]
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        return args[0] if args else hint

    def default(self, parameter: Parameter) -> object:
        """The field's default in its dataclass, else the parameter's own."""
        owner = self.case_type if parameter.owner == "case" else Settings
        field = {f.name: f for f in dataclasses.fields(owner)}[parameter.field]
        return parameter.default if field.default is dataclasses.MISSING else field.default

    def build(self, values: dict[str, object]) -> tuple[typing.Any, Settings]:
        """The case and settings from ``values`` (flag -> value; missing flags take their defaults).
        A bad value raises :class:`InvalidArgumentError` naming the flag, not the field."""
        fields: dict[str, dict[str, object]] = {"case": {}, "settings": {}}
        for parameter in self.parameters:
            value = values.get(parameter.flag)
            fields[parameter.owner][parameter.field] = self.default(parameter) if value is None else value
        try:
            return self.case_type(**fields["case"]), Settings(**fields["settings"])
        except InvalidArgumentError as error:
            raise InvalidArgumentError(self.in_flags(str(error))) from None

    def in_flags(self, message: str) -> str:
        """``message`` with a leading field name replaced by its flag."""
        for parameter in self.parameters:
            if message.startswith(f"{parameter.field} "):
                return parameter.flag + message[len(parameter.field):]
        return message

    def flag_values(self, case: object, settings: Settings) -> dict[str, object]:
        """Flag -> value of a case and settings (the inverse of :meth:`build`)."""
        return {p.flag: getattr(case if p.owner == "case" else settings, p.field) for p in self.parameters}


def _shared() -> tuple[Parameter, ...]:
    """The particle and numerical parameters every MPPM case shares."""
    return (
        Parameter("--particles-per-cell", "particles_per_cell", "case", "fluid particles per pressure cell per side"),
        Parameter("--support", "support", "case", "influence radius r_e in particle spacings"),
        Parameter("--jitter", "jitter", "case", "initial lattice jitter in [0, 1): particles move by up to "
                  "jitter/2 spacings per axis"),
        Parameter("--seed", "seed", "case", "random seed of the jitter"),
        Parameter("--diffusion", "diffusion", "settings", "particle Laplacian: particle smoothing (ps) or "
                  "smoothing difference (sd)", choices=METHODS),
        Parameter("--scheme", "scheme", "settings", "diffusion in time", choices=SCHEMES),
        Parameter("--cfl", "cfl", "settings", "dt = cfl h_p / max|u|"),
        Parameter("--dt", "dt", "settings", "fixed time step (checked against the limits)"),
        Parameter("--face-interpolation", "face_interpolation", "settings",
                  "particle-to-face velocity interpolation", choices=tuple(INTERPOLATIONS)),
    )


REGISTRY: dict[str, CaseSpec] = {
    spec.name: spec for spec in (
        CaseSpec("cavity", "Lid-driven cavity", cavity.CavityCase, cavity.setup, cavity.problem, (
            Parameter("--re", "reynolds", "case", "Reynolds number U L / nu (> 0)", default=100.0),
            Parameter("--mesh", "cells", "case", "pressure cells per side", default=32),
            *_shared(),
        )),
        CaseSpec("step", "Backward facing step flow", step.StepCase, step.setup, step.problem, (
            Parameter("--re", "reynolds", "case", "Reynolds number U_b 2h / nu (> 0), Armaly's", default=100.0),
            Parameter("--mesh", "inlet_cells", "case", "pressure cells across the inlet height h"),
            Parameter("--upstream", "upstream", "case", "inlet channel length in h"),
            Parameter("--downstream", "downstream", "case", "channel length behind the step in h"),
            *_shared(),
        )),
    )
}


def spec(name: str) -> CaseSpec:
    """The registered case ``name``."""
    if name not in REGISTRY:
        raise InvalidArgumentError(f"case = {name!r} is not one of {', '.join(map(repr, REGISTRY))}")
    return REGISTRY[name]
