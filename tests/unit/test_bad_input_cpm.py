"""Bad input to the CPM commands and the CPM/exact-solution API (issue 17 item 5): one line on stderr
under ``partflow: error:`` that names the flag as typed, its value and the allowed range, before any
computing; no traceback, no NaN, no overflow warning."""

import json
import warnings

import numpy as np
import pytest

from partflow import validation
from partflow.cases.cpm_water_hammer import head_rise_and_period, run_valve
from partflow.cli import main
from partflow.cli_common import ERROR_PREFIX
from partflow.cpm.scalar import ScalarCPM
from partflow.cpm.system_cpm import SystemCPM
from partflow.errors import InvalidArgumentError
from partflow.exact.isothermal import isothermal_riemann
from partflow.systems.characteristic import IsothermalSystem
from partflow.systems.scalar import BURGERS


def _one_error(capsys) -> str:
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.startswith(ERROR_PREFIX)]
    assert len(lines) == 1, err
    assert all(line.startswith(("usage:", " ", ERROR_PREFIX)) for line in err.splitlines()), err
    return lines[0]


@pytest.mark.parametrize(("argv", "expected"), [
    (["valve", "--t-end", "0"], "--t-end = 0 must exceed --t0 + 1.8 = 1.9"),
    (["valve", "--t-end", "0.005"], "--t-end = 0.005 must exceed --t0 + 1.8"),
    (["valve", "--t0", "20", "--t-end", "3"], "--t-end = 3 must exceed --t0 + 1.8 = 21.8"),
    (["shocktube", "--states", "700", "0", "800", "0"], "--states HL = 700 is outside the allowed range [-100, 100]"),
    (["shocktube", "--states", "1", "1e300", "1", "0"], "--states VL = 1e+300 is outside the allowed range"),
    (["shocktube", "--t-end", "1e300"], "--t-end = 1e+300 with 21 CPM particles needs about"),
    (["valve", "--t-end", "1e9"], "--t-end = 1e+09 needs about"),
    (["valve", "--size", "abc"], "argument --size: invalid int value: 'abc'"),
    (["valve", "--v0", "0"], "--v0 = 0 is outside the allowed range (0, 1e+150] for --system linear"),
    (["valve", "--v0", "1", "--system", "isothermal"], "--v0 = 1 is outside the allowed range (0, 1) for --system"),
    (["valve", "--closure-time", "-1"], "--closure-time = -1 is outside the allowed range [0, inf]"),
    (["valve", "--t0", "nan"], "--t0 must be finite, got nan"),
    (["burgers", "--size", "3"], "--size = 3 is outside the allowed range [4, inf]"),
    (["burgers", "--cells", "2", "--method", "upwind"], "--cells = 2 is outside the allowed range [4, inf]"),
    (["interaction", "--size", "-1"], "--size = -1 is outside the allowed range [4, inf]"),
    (["shocktube", "--t-end", "-1"], "--t-end = -1 is outside the allowed range (0, inf]"),
])
def test_each_reproducer_gives_one_line_naming_the_flag(argv, expected, tmp_path, capsys):
    try:
        status = main(["run", *argv, "--out", str(tmp_path / "o")])
    except SystemExit as stop:  # argparse's own errors
        status = stop.code
    assert status == 2
    assert expected in _one_error(capsys)
    assert not (tmp_path / "o").exists()  # refused before anything was made


def test_out_pointing_at_a_file_is_refused(tmp_path, capsys):
    target = tmp_path / "file"
    target.write_text("x")
    assert main(["run", "burgers", "--size", "9", "--out", str(target)]) == 2
    assert "--out" in _one_error(capsys)


@pytest.mark.parametrize(("argv", "flag"), [(["burgers", "--size", "20000000"], "--size = 20000000 needs about"),
                                            (["valve", "--size", "2000", "--method", "cpm"], "--size = 2000 needs"),
                                            (["shocktube", "--cells", "100000", "--method", "vanleer"],
                                             "--cells = 100000 needs about")])
def test_sizes_are_refused_from_a_memory_estimate(argv, flag, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(validation, "available_memory", lambda: 20_000_000)  # 20 MB: the limit is 10 MB
    assert main(["run", *argv, "--out", str(tmp_path)]) == 2
    line = _one_error(capsys)
    assert flag in line and "the limit is 10 MB (0.5 of the available memory)" in line


def test_valve_npz_carries_parameters_version_and_provenance_and_runs_announce_themselves(tmp_path, capsys):
    assert main(["run", "valve", "--size", "6", "--t-end", "2.5", "--method", "cpm", "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    assert "partflow: valve cpm: 6 particles per family" in captured.err
    assert "period not measured" in captured.out and "nan" not in captured.out
    data = np.load(tmp_path / "valve.npz")
    parameters = json.loads(str(data["parameters"]))
    assert parameters["t_end"] == 2.5 and parameters["size"] == 6 and parameters["case"] == "valve"
    provenance = json.loads(str(data["provenance"]))
    assert provenance["partflow"] == str(data["partflow_version"]) and provenance["solver"]
    assert "numba" in provenance["libraries"]


def test_isothermal_riemann_refuses_states_beyond_the_documented_range():
    with pytest.raises(InvalidArgumentError, match=r"v_left = 1e\+300 is outside the allowed range \[-100, 100\]"):
        isothermal_riemann(1, 1e300, 1, 0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        solution = isothermal_riemann(100, 100, -100, -100)  # the corners of the range compute without overflow
        assert np.isfinite(solution.h_star) and np.isfinite(solution.v_star)
        assert all(s is None or np.isfinite(s) for s in solution.shock_speeds)


def test_isothermal_cpm_refuses_initial_states_that_would_overflow():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(InvalidArgumentError, match=r"\|h\| reaches 800; the isothermal system accepts"):
            SystemCPM.from_profile(IsothermalSystem(), lambda x: 700.0 + 100.0 * (x > 0.5), lambda x: 0.0 * x,
                                   x_left=0.0, x_right=1.0, count=6, add_spacing=0.2)


def test_valve_runner_checks_its_sampling():
    with pytest.raises(InvalidArgumentError, match=r"sample_interval = 0 is outside the allowed range \(0, inf\]"):
        run_valve("cpm", 6, sample_interval=0.0)
    with pytest.raises(InvalidArgumentError, match=r"t_end = 0.001 is outside the allowed range \[0.002, inf\]"):
        run_valve("cpm", 6, t_end=0.001)
    with pytest.raises(InvalidArgumentError, match="no sample in the first plateau"):
        head_rise_and_period(np.linspace(0.0, 3.0, 31), np.zeros(31), 1e-3, 20.0)


def test_particles_and_shocks_outside_the_domain_are_refused():
    x = np.linspace(0.0, 1.2, 7)
    with pytest.raises(InvalidArgumentError, match=r"positions\[6\] = 1.2 lies outside the domain"):
        ScalarCPM(BURGERS, x, np.zeros(7), x_left=0.0, x_right=1.0, add_spacing=0.4)
    with pytest.raises(InvalidArgumentError, match=r"shock position shocks\[:, 0\]\[0\] = -0.5 lies outside"):
        ScalarCPM(BURGERS, x[:5], np.zeros(5), x_left=0.0, x_right=1.0, add_spacing=0.4, shocks=[(-0.5, 1.0, 0.0)])
    with pytest.raises(InvalidArgumentError, match=r"positions\[1\]\[6\] = 1.2 lies outside the domain"):
        SystemCPM(IsothermalSystem(), [x[:5], x], [np.zeros(5), np.zeros(7)], [], x_left=0.0, x_right=1.0,
                  add_spacing=0.2)
