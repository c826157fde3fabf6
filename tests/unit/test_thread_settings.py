"""``partflow --threads N`` / ``PARTFLOW_THREADS`` and the OpenMP wait policy (issue 17, item 2): one-line
errors, the precedence flag > PARTFLOW_THREADS > NUMBA_NUM_THREADS > default, and the settings reaching
numba and libgomp in a fresh ``partflow`` process (numba fixes its pool at import, libgomp reads
``OMP_WAIT_POLICY`` when it loads, so they must be set before either happens)."""

import os
import subprocess
import sys

import pytest

from partflow import thread_settings
from partflow.cli import main
from partflow.cli_common import ERROR_PREFIX
from partflow.errors import InvalidArgumentError
from partflow.thread_settings import ThreadSettings, apply, global_options, resolve, usable_cores

CORES = usable_cores()


@pytest.mark.parametrize("argv", [["--threads", "0"], ["--threads", "-1"], ["--threads", str(CORES + 1)],
                                  ["--threads", "x"], ["--threads", "1.5"], ["--threads=0"]])
def test_a_bad_thread_count_is_one_error_line_naming_the_flag(argv, capsys):
    assert main([*argv, "studies"]) == 2
    value = argv[-1].split("=")[-1]
    err = capsys.readouterr().err
    assert err.startswith(f"{ERROR_PREFIX} --threads {value}: ") and err.count("\n") == 1, err
    assert f"from 1 to {CORES}" in err


@pytest.mark.parametrize("value", ["0", str(CORES + 1), "two"])
def test_a_bad_partflow_threads_is_one_error_line_naming_the_variable(value, monkeypatch, capsys):
    monkeypatch.setenv("PARTFLOW_THREADS", value)
    assert main(["studies"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{ERROR_PREFIX} PARTFLOW_THREADS={value}: ") and err.count("\n") == 1, err


def test_a_bad_wait_policy_is_one_error_line(capsys):
    assert main(["--wait-policy", "sometimes", "studies"]) == 2
    assert capsys.readouterr().err == f"{ERROR_PREFIX} --wait-policy sometimes: not one of passive, active, libgomp\n"


def test_threads_after_the_sub_command_is_refused(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["run", "cavity", "--threads", "1", "--out", "o"])
    assert stop.value.code == 2
    assert f"{ERROR_PREFIX} unrecognized arguments: --threads 1" in capsys.readouterr().err


def test_global_options_are_read_before_the_sub_command_only():
    assert global_options(["--threads", "2", "--wait-policy=libgomp", "run", "cavity", "--threads", "x"]) == {
        "--threads": "2", "--wait-policy": "libgomp"}
    assert global_options(["--threads=1", "verify"]) == {"--threads": "1"}
    assert global_options(["--version"]) == {}
    assert global_options(["--threads"]) == {}  # no value: argparse reports it
    assert global_options(["run", "--threads", "1"]) == {}


def test_precedence_flag_then_partflow_threads_then_numba_num_threads_then_default():
    both = {"PARTFLOW_THREADS": "3", "NUMBA_NUM_THREADS": "2"}
    assert resolve({"--threads": "1"}, both, cores=4) == ThreadSettings(1, "--threads", "passive", "default")
    assert resolve({}, both, cores=4).threads == 3 and resolve({}, both, cores=4).threads_from == "PARTFLOW_THREADS"
    numba_only = resolve({}, {"NUMBA_NUM_THREADS": "2"}, cores=4)
    assert (numba_only.threads, numba_only.threads_from) == (2, "NUMBA_NUM_THREADS")
    default = resolve({}, {}, cores=4)
    assert (default.threads, default.threads_from) == (thread_settings.default_threads(4), "default")
    # a valid flag wins over a broken variable, which is then never read
    assert resolve({"--threads": "2"}, {"PARTFLOW_THREADS": "0"}, cores=4).threads == 2


def test_wait_policy_precedence_and_what_reaches_the_environment(monkeypatch):
    monkeypatch.delitem(sys.modules, "numba", raising=False)  # as at the start of the command: env only
    environ = {"OMP_WAIT_POLICY": "PASSIVE"}
    settings = resolve({"--wait-policy": "libgomp"}, environ, cores=2)
    assert settings.wait_policy_from == "--wait-policy"
    apply(settings, environ)
    assert "OMP_WAIT_POLICY" not in environ  # libgomp's own default
    users = {"OMP_WAIT_POLICY": "active"}
    apply(resolve({}, users, cores=2), users)
    assert users["OMP_WAIT_POLICY"] == "active"  # the user's value, as written
    fresh: dict[str, str] = {}
    settings = resolve({}, fresh, cores=2)
    apply(settings, fresh)
    assert fresh["OMP_WAIT_POLICY"] == "PASSIVE"
    assert settings.describe() == f"{settings.threads} thread{'s' if settings.threads != 1 else ''} (default), " \
                                  "wait policy passive (default)"


def test_apply_before_numba_is_imported_sets_its_pool_size(monkeypatch):
    monkeypatch.delitem(sys.modules, "numba", raising=False)
    environ = {"NUMBA_NUM_THREADS": "7"}
    apply(ThreadSettings(1, "--threads", "passive", "default"), environ)
    assert environ == {"NUMBA_NUM_THREADS": "1", "OMP_WAIT_POLICY": "PASSIVE"}


def test_apply_after_numba_is_imported_sets_the_count_within_its_pool():
    import numba

    pool, previous = int(numba.config.NUMBA_NUM_THREADS), numba.get_num_threads()
    with pytest.raises(InvalidArgumentError, match=f"--threads {pool + 1}: numba was started in this process with "
                                                   f"{pool} thread"):
        apply(ThreadSettings(pool + 1, "--threads", "passive", "default"), {})
    try:
        apply(ThreadSettings(1, "--threads", "passive", "default"), {})
        assert numba.get_num_threads() == 1
    finally:
        numba.set_num_threads(previous)


def _fresh_process(code: str, argv: list[str], tmp_path, **env: str) -> subprocess.CompletedProcess:
    """``code`` in a new interpreter with ``sys.argv[1:] = argv``, without the thread settings of this one,
    numba on its omp layer and libgomp printing its settings (``OMP_DISPLAY_ENV``)."""
    base = {k: v for k, v in os.environ.items() if k not in ("NUMBA_NUM_THREADS", "PARTFLOW_THREADS",
                                                           "OMP_WAIT_POLICY", "NUMBA_THREADING_LAYER")}
    done = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, cwd=tmp_path,
                          env={**base, "NUMBA_THREADING_LAYER": "omp", "OMP_DISPLAY_ENV": "VERBOSE", **env},
                          timeout=900, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    return done


PROBE = """
import sys
import numba
@numba.njit(parallel=True)
def total(n):
    s = 0
    for i in numba.prange(n):
        s += i
    return s
total(10)
print("PROBE", numba.get_num_threads(), numba.config.NUMBA_NUM_THREADS, numba.threading_layer())
"""


def test_threads_flag_reaches_numba_libgomp_and_the_checkpoint(tmp_path):
    code = ("import sys\nfrom partflow.cli import main\nrc = main(sys.argv[1:])\nassert rc == 0, rc\n" + PROBE +
            "from partflow.mppm.controller import load_state\n"
            "print('RECORDED', load_state('run/checkpoint.npz')[0].provenance[-1]['threads'])\n")
    argv = ["--threads", "1", "run", "cavity", "--re", "100", "--mesh", "8", "--t-end", "0.05", "--no-progress",
            "--out", "run"]
    done = _fresh_process(code, argv, tmp_path, PARTFLOW_THREADS=str(CORES))  # the flag wins
    assert "PROBE 1 1 omp" in done.stdout  # the pool itself has one thread: set before numba's import
    assert "RECORDED 1" in done.stdout
    assert "GOMP_SPINCOUNT = '0'" in done.stderr  # passive: libgomp's workers never spin


def test_partflow_threads_and_the_libgomp_policy_reach_a_fresh_process(tmp_path):
    code = ("import sys\nfrom partflow.cli import main\ntry:\n    main(sys.argv[1:])\nexcept SystemExit:\n"
            "    pass\n" + PROBE)
    done = _fresh_process(code, ["--wait-policy", "libgomp", "--version"], tmp_path, PARTFLOW_THREADS="1",
                          NUMBA_NUM_THREADS=str(CORES))
    assert "PROBE 1 1 omp" in done.stdout
    spin = [line for line in done.stderr.splitlines() if "GOMP_SPINCOUNT" in line]
    assert spin and "'0'" not in spin[0], spin  # libgomp's default: spin a while before sleeping


def test_numbas_own_variable_obeys_the_same_range():
    with pytest.raises(InvalidArgumentError, match=r"NUMBA_NUM_THREADS=8: more threads than the 2 usable cores"):
        resolve({}, {"NUMBA_NUM_THREADS": "8"}, cores=2)
    with pytest.raises(InvalidArgumentError, match=r"NUMBA_NUM_THREADS=x: not a whole number"):
        resolve({}, {"NUMBA_NUM_THREADS": "x"}, cores=2)


def test_a_global_option_after_the_command_says_where_it_goes(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["run", "cavity", "--threads", "1", "--out", "unused"])
    assert stop.value.code == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert last.startswith(f"{ERROR_PREFIX} unrecognized arguments: --threads 1;") and "before the command" in last
