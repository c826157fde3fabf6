"""benchmarks/threading_table.py on synthetic outputs: the run line it parses, the interleaved order, the
medians, the verdict (best worst case, within 15 % of the best idle figure) and the report section it
writes into reports/benchmarks.md."""

import argparse
import importlib
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


@pytest.fixture
def table(monkeypatch):
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    return importlib.import_module("threading_table")


SUMMARY = ("cavity Re=100 SD mesh 32x32: t = 5 after 320 steps, residual 0.0458, monitor 0.09375; run 2.5 s "
           "(diffusion 1.5 s), kernel compilation 0.6 s apart; output in /tmp/x\n")


def test_the_run_line_gives_run_and_compile_seconds(table):
    assert table.parse_run("compiling kernels\n" + SUMMARY) == (2.5, 0.6)
    with pytest.raises(ValueError, match="no 'run X s"):
        table.parse_run("cavity: t = 5 after 320 steps\n")


def test_configurations_and_their_commands(table):
    configs = table.configurations((1, 2))
    assert len(configs) == 6 and sum(c.layer == "workqueue" for c in configs) == 2
    assert all(c.wait_policy is None for c in configs if c.layer == "workqueue")  # workqueue: one per count
    command = table.Configuration(2, "omp", "libgomp").command(32, 5.0, Path("o"))
    assert command[1:] == ["-m", "partflow", "--threads", "2", "--wait-policy", "libgomp", "run", "cavity", "--re",
                           "100", "--mesh", "32", "--t-end", "5", "--no-progress", "--out", "o", "--overwrite"]
    env = table.Configuration(1, "workqueue").environment({"NUMBA_NUM_THREADS": "2", "OMP_WAIT_POLICY": "ACTIVE",
                                                           "PARTFLOW_THREADS": "2", "PATH": "/bin"})
    assert env == {"PATH": "/bin", "NUMBA_THREADING_LAYER": "workqueue"}


def test_rounds_interleave_every_configuration_idle_and_loaded(table):
    configs = table.configurations((1, 2))
    order = table.schedule(configs, 3)
    assert len(order) == 3 * len(configs) * 2
    for index in range(3):
        stretch = [(c, load) for r, c, load in order if r == index]
        assert sorted(map(str, stretch)) == sorted(str((c, load)) for c in configs for load in table.LOADS)
    firsts = [next(c for r, c, _ in order if r == index) for index in range(3)]
    assert len(set(firsts)) == 3  # each round starts elsewhere
    assert order[0][2] == "idle" and next(load for r, _, load in order if r == 1) == "loaded"


def _samples(table, figures):
    return {config: {"idle": list(idle), "loaded": list(loaded)} for config, (idle, loaded) in
            zip(table.configurations((1, 2)), figures, strict=True)}


def test_medians_and_verdict_within_the_margin(table):
    figures = [((2.4, 2.6, 9.0), (3.0, 3.1, 3.2)),   # 1 thread libgomp: median idle 2.6, loaded 3.1
               ((2.5, 2.5, 2.5), (3.0, 3.0, 3.0)),   # 1 thread passive
               ((2.6, 2.6, 2.6), (3.3, 3.3, 3.3)),   # 1 thread workqueue
               ((1.5, 1.6, 1.7), (25.0, 21.0, 26.0)),  # 2 threads libgomp: best idle, terrible loaded
               ((1.7, 1.7, 1.8), (2.7, 2.8, 2.6)),   # 2 threads passive: best worst case
               ((1.9, 1.9, 1.9), (2.9, 2.9, 2.9))]   # 2 threads workqueue
    samples = _samples(table, figures)
    rows = table.summarise(samples)
    assert [(row.idle, row.loaded) for row in rows][:1] == [(2.6, 3.1)]
    assert rows[3].worst == 25.0
    text = table.verdict(rows)
    assert text == ("Best idle median: 2 threads, omp, libgomp default wait, 1.60 s. Best worst case of the "
                    "configurations within 15 % of it: **2 threads, omp, OMP_WAIT_POLICY=PASSIVE** (2.70 s; idle "
                    "1.70 s, 6 % above the best).")
    assert table.verdict(rows, table.Configuration(2, "omp", "passive")).endswith("These are partflow's defaults.")
    other = table.verdict(rows, table.Configuration(1, "omp", "passive"))
    assert other.endswith("partflow's defaults (1 thread, omp, OMP_WAIT_POLICY=PASSIVE): worst case 3.00 s, 11 % "
                          "above that choice; idle median 56 % above the best.")
    args = argparse.Namespace(rounds=3, t_end=5.0, mesh=32, burners=2)
    report = table.render(rows, samples, ["machine: test"], args, table.Configuration(2, "omp", "passive"))
    assert "| 2 threads, omp, OMP_WAIT_POLICY=PASSIVE (partflow's defaults) | 1.70 | 2.70 | 1.59 | 1.06 | 1.69 |" \
        in report
    assert "| 2 threads, omp, libgomp default wait | 1.5, 1.6, 1.7 | 25.0, 21.0, 26.0 |" in report
    assert report.startswith("# Threading on a shared machine\n") and "- machine: test" in report


def test_verdict_names_a_better_worst_case_that_is_too_slow_idle(table):
    figures = [((3.0,), (3.2,)), ((3.0,), (3.1,)), ((3.0,), (3.3,)), ((1.5,), (20.0,)), ((1.6,), (8.0,)),
               ((1.7,), (9.0,))]
    text = table.verdict(table.summarise(_samples(table, figures)))
    assert "within 15 % of it: **2 threads, omp, OMP_WAIT_POLICY=PASSIVE** (8.00 s; idle 1.60 s, 7 % above" in text
    assert text.endswith("Best worst case of all: 1 thread, omp, OMP_WAIT_POLICY=PASSIVE (3.10 s), whose idle median "
                         "3.00 s is 100 % above the best: not within 15 %.")


def test_the_section_replaces_its_old_copy_or_is_appended(table):
    report = "# Threading on a shared machine\n\ntext\n\n| a |\n"
    section = table.as_section(report)
    assert section.startswith("## Threading on a shared machine\n")
    old = "# Benchmarks\n\n## A\n\na\n\n## Threading on a shared machine\n\nold\n\n## Z\n\nz\n"
    assert table.splice(old, section) == ("# Benchmarks\n\n## A\n\na\n\n## Threading on a shared machine\n\ntext\n\n"
                                          "| a |\n\n## Z\n\nz\n")
    assert table.splice("# Benchmarks\n\n## A\n\na\n", section) == ("# Benchmarks\n\n## A\n\na\n\n"
                                                                     "## Threading on a shared machine\n\ntext\n\n"
                                                                     "| a |\n")
    once = table.splice("# Benchmarks\n", section)
    assert table.splice(once, section) == once


def test_the_benchmark_report_includes_the_threading_table(table, tmp_path, monkeypatch):
    report = importlib.import_module("report")
    threading_md = tmp_path / "threading.md"
    monkeypatch.setattr(report, "THREADING_REPORT", threading_md)
    assert "Threading on a shared machine" not in report.render({"benchmarks": []})
    threading_md.write_text("# Threading on a shared machine\n\n| row |\n")
    assert report.render({"benchmarks": []}).endswith("## Threading on a shared machine\n\n| row |\n")
