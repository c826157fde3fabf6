"""Provenance-keyed results: stored runs by other code or settings are recomputed, never reused."""

import json

import numpy as np
import pytest

from partflow import provenance, store
from partflow.errors import InvalidArgumentError
from partflow.fv.mac import MACResult
from partflow.io import load_checkpoint, save_checkpoint
from partflow.mppm.cavity import CavityCase, run_case
from partflow.mppm.controller import load_state, save_state
from partflow.mppm.solver import Settings
from partflow.verification.studies.common import MAC_SCALARS, cached_mac_run


def test_import_closure_follows_imports_and_not_whole_packages():
    closure = provenance.import_closure(("partflow.vtk_files",))
    names = {path.relative_to(provenance.PACKAGE).as_posix() for path in closure}
    assert {"vtk_files.py", "io.py", "__init__.py", "errors.py", "validation.py", "kernel_cache.py"} <= names
    assert not any(name.startswith(("mppm/", "cpm/", "operators/")) for name in names)
    mppm = {path.relative_to(provenance.PACKAGE).as_posix() for path in provenance.import_closure(("partflow.mppm",))}
    assert {"mppm/step.py", "mppm/impl/kernels.py", "operators/impl/operator_kernels.py"} <= mppm
    assert not any(name.startswith("cpm/") for name in mppm)


def test_closure_digest_changes_with_any_source_in_the_closure(tmp_path, monkeypatch):
    package = tmp_path / "partflow"
    (package / "sub").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "sub" / "__init__.py").write_text("")
    (package / "sub" / "a.py").write_text("from . import b\nfrom partflow.c import thing\n")
    (package / "sub" / "b.py").write_text("X = 1\n")
    (package / "c.py").write_text("thing = 2\n")
    (package / "unrelated.py").write_text("Y = 3\n")
    monkeypatch.setattr(provenance, "PACKAGE", package)
    names = {p.relative_to(package).as_posix() for p in provenance.import_closure(("partflow.sub.a",))}
    assert names == {"__init__.py", "sub/__init__.py", "sub/a.py", "sub/b.py", "c.py"}
    digest = provenance.closure_digest.__wrapped__  # the cached one is fixed for the process
    before = digest(("partflow.sub.a",))
    (package / "unrelated.py").write_text("Y = 4\n")
    assert digest(("partflow.sub.a",)) == before
    (package / "c.py").write_text("thing = 3\n")
    assert digest(("partflow.sub.a",)) != before


def _mac(value: float) -> MACResult:
    return MACResult(mesh=None, reynolds=100.0, u_face=np.full((3, 2), value), v_face=np.zeros((2, 3)),
                     pressure=np.zeros((2, 2)), time=1.0, steps=3, dt=0.1, steady=True, residual=1e-9,
                     history=[(0.0, 1.0), (1.0, 0.5)])


def _build(fields, history, scalars):
    return MACResult(mesh=None, reynolds=100.0, **fields, history=history, **scalars)


def test_cached_mac_run_reuses_only_a_run_with_the_same_key(tmp_path, capsys):
    path = tmp_path / "fv_case.npz"
    calls = []

    def compute(value=1.0):
        calls.append(value)
        return _mac(value)

    first = cached_mac_run(path, compute, _build, settings={"n": 2})
    again = cached_mac_run(path, compute, _build, settings={"n": 2})
    assert calls == [1.0] and np.array_equal(again.u_face, first.u_face) and again.history == first.history
    assert {k: getattr(again, k) for k in MAC_SCALARS} == {k: getattr(first, k) for k in MAC_SCALARS}
    other = cached_mac_run(path, lambda: compute(2.0), _build, settings={"n": 3})
    assert calls == [1.0, 2.0] and other.u_face[0, 0] == 2.0
    assert "settings" in capsys.readouterr().err


def test_a_run_stored_by_other_code_is_recomputed_or_refused(tmp_path, capsys):
    path = tmp_path / "fv_case.npz"
    cached_mac_run(path, lambda: _mac(1.0), _build, settings={})
    arrays, meta = load_checkpoint(path)
    meta["key"]["sources"] = "000000000000"
    save_checkpoint(path, arrays, meta)
    with store.policy("cached-only"), pytest.raises(store.StaleResultError, match="STALE.*sources"):
        cached_mac_run(path, lambda: _mac(5.0), _build, settings={})
    assert cached_mac_run(path, lambda: _mac(5.0), _build, settings={}).u_face[0, 0] == 5.0
    assert "computing it" in capsys.readouterr().err
    assert cached_mac_run(path, lambda: _mac(6.0), _build, settings={}).u_face[0, 0] == 5.0  # now current: reused


def test_unkeyed_and_corrupt_files_are_recomputed(tmp_path):
    path = tmp_path / "old.npz"
    save_checkpoint(path, {"u_face": np.zeros((3, 2)), "v_face": np.zeros((2, 3)), "pressure": np.zeros((2, 2)),
                           "history": np.zeros((1, 2))}, {k: 0 for k in MAC_SCALARS})
    assert cached_mac_run(path, lambda: _mac(7.0), _build, settings={}).u_face[0, 0] == 7.0
    path.write_bytes(path.read_bytes()[:40])
    assert cached_mac_run(path, lambda: _mac(8.0), _build, settings={}).u_face[0, 0] == 8.0
    with store.policy("cached-only"), pytest.raises(store.StaleResultError, match="not computed"):
        cached_mac_run(tmp_path / "missing.npz", lambda: _mac(1.0), _build, settings={})


def test_unknown_policy_is_refused():
    with pytest.raises(InvalidArgumentError, match="reuse policy = 'sometimes'"), store.policy("sometimes"):
        pass


def test_an_mppm_checkpoint_by_other_solver_sources_is_recomputed(tmp_path, capsys):
    case, settings = CavityCase(reynolds=100.0, cells=6), Settings(diffusion="sd")
    _, first = run_case(case, settings, 0.1, tmp_path)
    checkpoint = tmp_path / "checkpoint.npz"
    _, reloaded = run_case(case, settings, 0.1, tmp_path)
    assert reloaded.wall_seconds == first.wall_seconds  # the finished run was reused, not rerun
    state, meta = load_state(checkpoint)
    state.provenance[0]["solver"] = "not-this-code"
    save_state(checkpoint, state, meta)
    with store.policy("cached-only"), pytest.raises(store.StaleResultError, match="solver 'not-this-code'"):
        run_case(case, settings, 0.1, tmp_path)
    _, rerun = run_case(case, settings, 0.1, tmp_path)
    assert "computed by other code" in capsys.readouterr().err
    assert np.array_equal(rerun.velocities, first.velocities)
    assert json.dumps(load_state(checkpoint)[0].provenance[0]["solver"]) != '"not-this-code"'


def test_cached_only_refuses_to_finish_an_unfinished_run(tmp_path):
    case, settings = CavityCase(reynolds=100.0, cells=6), Settings(diffusion="sd")
    run_case(case, settings, 0.02, tmp_path)
    with store.policy("cached-only"), pytest.raises(store.StaleResultError, match="unfinished"):
        run_case(case, settings, 0.2, tmp_path)
