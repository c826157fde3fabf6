"""A visible first compile: ``compiling kernels (first run only, about N s)`` on stderr when a run's kernels
are not in numba's cache (N measured at the last cold compile, else an estimate), nothing when they are;
compile time kept out of the progress bar's ETA; ``partflow warmup`` covers every kernel package."""

import sys
import textwrap
from pathlib import Path

import pytest

import partflow
from partflow import kernels, warmup


@pytest.fixture
def kernel_group(tmp_path, monkeypatch):
    """A group ``probe`` of one impl package with one cached kernel, compiled into ``tmp_path``."""
    impl = tmp_path / "probe_pkg" / "impl"
    impl.mkdir(parents=True)
    (tmp_path / "probe_pkg" / "__init__.py").write_text("")
    (impl / "__init__.py").write_text("")
    (impl / "adder.py").write_text(textwrap.dedent("""\
        import numba

        @numba.njit(cache=True)
        def add(a, b):
            return a + b
        """))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setattr(kernels, "GROUPS", {"probe": ("probe_pkg.impl",)})
    monkeypatch.setattr(kernels, "ESTIMATE_SECONDS", {"probe": 7.0})
    yield impl
    for name in [name for name in sys.modules if name.startswith("probe_pkg")]:
        del sys.modules[name]


def _add():
    from probe_pkg.impl.adder import add

    return add


def test_a_cold_cache_announces_the_compile_and_records_its_seconds(kernel_group, capsys):
    assert kernels.cold_packages("probe") == ["probe_pkg.impl"]
    with kernels.compile_visibly("probe"):
        assert _add()(1, 2) == 3
    assert capsys.readouterr().err == "compiling kernels (first run only, about 7 s, estimated)\n"
    assert kernels.recorded_seconds("probe") > 0
    assert kernels.cold_packages("probe") == []
    with kernels.compile_visibly("probe"):  # cached now: nothing to say
        assert _add()(2.0, 3.0) == 5.0
    assert capsys.readouterr().err == ""


def test_a_measured_compile_gives_the_figure(kernel_group, capsys):
    with kernels.compile_visibly("probe"):
        _add()(1, 2)
    capsys.readouterr()
    kernels.record_seconds("probe", 42.4)
    for index in kernel_group.glob("__pycache__/*.nb[ic]"):
        index.unlink()  # what the stale-cache guard does after an edit of an impl/ source
    assert kernels.compile_notice("probe") == "compiling kernels (first run only, about 42 s, as last measured)"


def test_no_notice_when_nothing_compiles(kernel_group, capsys):
    with kernels.compile_visibly("probe"):
        pass  # a command that stops at a bad argument before any kernel runs
    assert capsys.readouterr().err == ""
    assert kernels.recorded_seconds("probe") is None


def test_every_kernel_package_belongs_to_a_warmup_group():
    root = Path(partflow.__file__).parent
    packages = {".".join(("partflow", *p.parent.relative_to(root).parts)) for p in root.glob("**/impl/__init__.py")}
    grouped = {package for group in kernels.GROUPS.values() for package in group}
    assert packages == grouped and set(warmup.RUNS) == set(kernels.GROUPS)


def test_warmup_calls_every_kernel_of_a_group(capsys):
    result = warmup.warm_up("fv")
    assert result.kernels >= 2 and result.uncalled == []


def test_warmup_command_reports_each_group(monkeypatch, capsys):
    from partflow.cli import main

    monkeypatch.setattr(warmup, "RUNS", dict.fromkeys(kernels.GROUPS, lambda: None))
    monkeypatch.setattr(kernels, "record_seconds", lambda group, seconds: None)
    assert main(["warmup"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split(":")[0] for line in lines] == [f"warmup {g}" for g in kernels.GROUPS] + ["warmup"]


def test_compile_time_stays_out_of_the_eta(tmp_path, monkeypatch):
    """A first step that spends 100 s in numba moves the bar's start by 100 s (its mean-rate ETA and
    elapsed time count the run only)."""
    import contextlib

    from partflow import cli_mppm
    from partflow.cli import main
    from partflow.mppm import controller
    from partflow.timing import CompileTime

    bars = []

    class Bar(cli_mppm.tqdm):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            bars.append((self, getattr(self, "start_t", None)))  # a disabled bar keeps no clock

    calls = []

    @contextlib.contextmanager
    def slow_first_compile():
        calls.append(1)
        yield CompileTime(100.0 if len(calls) == 1 else 0.0)

    monkeypatch.setattr(cli_mppm, "tqdm", Bar)
    monkeypatch.setattr(controller, "compile_seconds", slow_first_compile)
    assert main(["run", "cavity", "--mesh", "8", "--t-end", "0.2", "--out", str(tmp_path / "shown")]) == 0
    bar, created = bars[0]
    assert bar.smoothing == 0 and 99.0 < bar.start_t - created < 101.0
    calls.clear()  # the same with the bar hidden
    assert main(["run", "cavity", "--mesh", "8", "--t-end", "0.2", "--no-progress", "--out", str(tmp_path / "no")]) == 0
