"""Threading on a shared machine: ``partflow run cavity`` under each thread configuration, idle and
beside competing CPU-bound processes (issue 17, item 2).

Usage (from the repository root, on an otherwise quiet machine; the report says how long it took)::

    python benchmarks/threading_table.py [--rounds 3] [--t-end 5] [--mesh 32] [--burners 2]
        [--out reports/threading.md] [--benchmarks reports/benchmarks.md]

Each configuration (:func:`configurations`: 1 and 2 threads; numba's ``omp`` layer with libgomp's
default wait policy and with ``OMP_WAIT_POLICY=PASSIVE``, and its ``workqueue`` layer, whose workers
always sleep, so it runs once per thread count) runs ``partflow run cavity --re 100 --mesh 32 --t-end 5``
in a fresh process, once idle and once "loaded", with ``--burners`` processes spinning (``while True:
pass``) started before the run and killed after it. A round runs every configuration idle and loaded,
and the rounds interleave (each round in another order), so a slow stretch of the machine slows
every configuration alike rather than one block. The figure is the run's own wall time as the run
prints it, which leaves out numba's kernel compilation and cache loads (``kernel compilation ... s
apart``) and the process start; one untimed run per layer fills numba's cache first.

The script decides nothing: it writes the table, the machine facts and which configuration the issue's
rule picks (of those whose idle median lies within 15 % of the best idle median, the one with the best
worst case, the larger of its idle and loaded medians), the best worst case of all where that is
another, and how partflow's defaults compare, to ``--out``, and the same section into
``--benchmarks`` where that file exists (``benchmarks/report.py`` includes ``--out`` in the report it
writes too).
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from importlib.metadata import version
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The thread settings partflow and numba read: the child processes get none of them from this one.
THREAD_VARIABLES = ("NUMBA_NUM_THREADS", "PARTFLOW_THREADS", "OMP_WAIT_POLICY", "NUMBA_THREADING_LAYER")
#: The idle-time margin the issue allows the configuration with the best worst case.
IDLE_MARGIN = 0.15
RUN_PATTERN = re.compile(r"\brun (\d+(?:\.\d+)?) s\b")
COMPILE_PATTERN = re.compile(r"kernel compilation (\d+(?:\.\d+)?) s apart")
BURNER = "while True: pass"
LOADS = ("idle", "loaded")


def run_arguments(mesh: int, t_end: float, out: Path) -> list[str]:
    """The ``partflow`` sub-command every configuration runs."""
    return ["run", "cavity", "--re", "100", "--mesh", str(mesh), "--t-end", f"{t_end:g}", "--no-progress",
            "--out", str(out), "--overwrite"]


@dataclass(frozen=True)
class Configuration:
    """Thread count, numba threading layer and (``omp`` only) ``--wait-policy`` of one configuration."""

    threads: int
    layer: str
    wait_policy: str | None = None

    @property
    def label(self) -> str:
        wait = {"libgomp": ", libgomp default wait", "passive": ", OMP_WAIT_POLICY=PASSIVE", None: ""}
        return f"{self.threads} thread{'s' if self.threads > 1 else ''}, {self.layer}{wait[self.wait_policy]}"

    def command(self, mesh: int, t_end: float, out: Path) -> list[str]:
        wait = ["--wait-policy", self.wait_policy] if self.wait_policy else []
        return [sys.executable, "-m", "partflow", "--threads", str(self.threads), *wait,
                *run_arguments(mesh, t_end, out)]

    def environment(self, base: dict[str, str]) -> dict[str, str]:
        env = {key: value for key, value in base.items() if key not in THREAD_VARIABLES}
        return {**env, "NUMBA_THREADING_LAYER": self.layer}


def configurations(threads: Sequence[int] = (1, 2)) -> list[Configuration]:
    """For each thread count: ``omp`` with libgomp's default wait policy, ``omp`` passive, ``workqueue``."""
    return [config for count in threads for config in (Configuration(count, "omp", "libgomp"),
                                                       Configuration(count, "omp", "passive"),
                                                       Configuration(count, "workqueue"))]


def parse_run(stdout: str) -> tuple[float, float]:
    """``(run seconds, kernel compilation seconds)`` from the summary line of ``partflow run cavity``."""
    run, compiled = RUN_PATTERN.search(stdout), COMPILE_PATTERN.search(stdout)
    if run is None or compiled is None:
        raise ValueError(f"no 'run X s ... kernel compilation Y s apart' line in the output: {stdout[-300:]!r}")
    return float(run.group(1)), float(compiled.group(1))


def _run(config: Configuration, mesh: int, t_end: float, out: Path, burners: int) -> float:
    """The run seconds of one ``partflow run`` of ``config``, beside ``burners`` spinning processes."""
    spinning = [subprocess.Popen([sys.executable, "-c", BURNER]) for _ in range(burners)]
    try:
        done = subprocess.run(config.command(mesh, t_end, out), env=config.environment(dict(os.environ)),
                              capture_output=True, text=True, check=False, timeout=1800)
    finally:
        for process in spinning:
            process.kill()
            process.wait()
    if done.returncode != 0:
        raise RuntimeError(f"{config.label}: partflow run failed ({done.returncode}): {done.stderr.strip()[-500:]}")
    return parse_run(done.stdout)[0]


def schedule(configs: Sequence[Configuration], rounds: int) -> list[tuple[int, Configuration, str]]:
    """``(round, configuration, load)`` in running order: every configuration idle and loaded in each
    round, the order of the configurations rotated by one and the order of idle and loaded swapped
    from round to round."""
    order = []
    for index in range(rounds):
        shift = index % len(configs)
        loads = LOADS if index % 2 == 0 else LOADS[::-1]
        order += [(index, config, load) for config in [*configs[shift:], *configs[:shift]] for load in loads]
    return order


@dataclass
class Row:
    """One configuration's medians (seconds) over the rounds."""

    config: Configuration
    idle: float
    loaded: float

    @property
    def worst(self) -> float:
        return max(self.idle, self.loaded)


def summarise(samples: dict[Configuration, dict[str, list[float]]]) -> list[Row]:
    """The medians of each configuration's idle and loaded run seconds, in the order of ``samples``."""
    return [Row(config, statistics.median(times["idle"]), statistics.median(times["loaded"]))
            for config, times in samples.items()]


def verdict(rows: Sequence[Row], default: Configuration | None = None) -> str:
    """The issue's choice: of the configurations whose idle median is within :data:`IDLE_MARGIN` of the
    best idle median, the one with the best worst case; the best worst case of all where that is
    another; with ``default``, how partflow's defaults compare."""
    fastest = min(rows, key=lambda row: row.idle)
    eligible = [row for row in rows if row.idle <= (1 + IDLE_MARGIN) * fastest.idle]
    chosen, best = min(eligible, key=lambda row: row.worst), min(rows, key=lambda row: row.worst)
    margin = f"{100 * IDLE_MARGIN:.0f} %"

    def above(value: float, reference: float) -> str:
        return f"{100 * (value / reference - 1):.0f} %"

    text = (f"Best idle median: {fastest.config.label}, {fastest.idle:.2f} s. Best worst case of the configurations "
            f"within {margin} of it: **{chosen.config.label}** ({chosen.worst:.2f} s; idle {chosen.idle:.2f} s, "
            f"{above(chosen.idle, fastest.idle)} above the best).")
    if best is not chosen:
        text += (f" Best worst case of all: {best.config.label} ({best.worst:.2f} s), whose idle median "
                 f"{best.idle:.2f} s is {above(best.idle, fastest.idle)} above the best: not within {margin}.")
    mine = next((row for row in rows if row.config == default), None)
    if mine is chosen:
        text += " These are partflow's defaults."
    elif mine is not None:
        text += (f" partflow's defaults ({mine.config.label}): worst case {mine.worst:.2f} s, "
                 f"{above(mine.worst, chosen.worst)} above that choice; idle median {above(mine.idle, fastest.idle)} "
                 "above the best.")
    return text


def render(rows: Sequence[Row], samples: dict[Configuration, dict[str, list[float]]], facts: Sequence[str],
           args: argparse.Namespace, default: Configuration | None) -> str:
    """The markdown report: set-up, machine facts, the medians table, the verdict and every run's seconds."""
    best_idle = min(row.idle for row in rows)
    command = " ".join(run_arguments(args.mesh, args.t_end, Path("TMP")))
    lines = ["# Threading on a shared machine", "",
             f"Written by `python benchmarks/threading_table.py --rounds {args.rounds} --t-end {args.t_end:g} "
             f"--mesh {args.mesh} --burners {args.burners}`. Each configuration runs `partflow --threads N "
             f"[--wait-policy P] {command}` in a fresh process, idle and beside {args.burners} spinning "
             "processes (`python -c 'while True: pass'`, started before the run and killed after it), "
             f"{args.rounds} interleaved round(s), each round in another order. Figures: medians of the run's "
             "own wall time as `partflow run` prints it, without numba's kernel compilation and the process "
             "start; one untimed run per threading layer filled numba's cache first. The workqueue layer's "
             "workers always sleep, so it has no wait-policy variants. 'worst' is the larger of a "
             "configuration's idle and loaded medians.", ""]
    lines += [f"- {fact}" for fact in facts] + [""]
    lines += ["| configuration | idle median (s) | loaded median (s) | loaded/idle | idle/best idle "
              "| worst/best idle |", "|---|---|---|---|---|---|"]
    for row in rows:
        mark = " (partflow's defaults)" if row.config == default else ""
        lines.append(f"| {row.config.label}{mark} | {row.idle:.2f} | {row.loaded:.2f} | {row.loaded / row.idle:.2f} | "
                     f"{row.idle / best_idle:.2f} | {row.worst / best_idle:.2f} |")
    lines += ["", verdict(rows, default), "", "Every run (seconds, in round order):", "",
              "| configuration | idle | loaded |", "|---|---|---|"]
    for config, times in samples.items():
        lines.append(f"| {config.label} | {', '.join(f'{t:.1f}' for t in times['idle'])} | "
                     f"{', '.join(f'{t:.1f}' for t in times['loaded'])} |")
    return "\n".join(lines) + "\n"


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def numba_default_layer() -> str:
    """The threading layer numba picks here without ``NUMBA_THREADING_LAYER`` (a tiny parallel kernel in
    a fresh process)."""
    code = ("import numba\n@numba.njit(parallel=True)\ndef f(n):\n    s = 0\n    for i in numba.prange(n):\n"
            "        s += i\n    return s\nf(10)\nprint(numba.threading_layer())")
    env = {key: value for key, value in os.environ.items() if key not in THREAD_VARIABLES}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=False)
    return done.stdout.strip() or f"unknown ({done.stderr.strip()[-200:]})"


def machine_facts(load_before: tuple[float, float, float], layer: str) -> list[str]:
    from partflow.provenance import git_revision
    from partflow.thread_settings import usable_cores

    other = ", ".join(f"{k}={os.environ[k]}" for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS") if k in os.environ)
    return [f"machine: {_cpu_model()}, {usable_cores()} usable cores ({os.cpu_count()} online), {platform.platform()}",
            f"load average before the first run: {', '.join(f'{v:.2f}' for v in load_before)}; "
            f"after the last: {', '.join(f'{v:.2f}' for v in os.getloadavg())}",
            f"python {platform.python_version()}, numba {version('numba')}, numpy {version('numpy')}, "
            f"llvmlite {version('llvmlite')}; numba's threading layer without NUMBA_THREADING_LAYER: {layer}"
            + (f"; inherited: {other}" if other else ""),
            f"partflow revision {git_revision(ROOT / 'src' / 'partflow')}",
            f"written {datetime.now(UTC).strftime('%Y-%m-%d %H:%M UTC')}"]


def measure(configs: Sequence[Configuration], args: argparse.Namespace,
            log: bool = True) -> dict[Configuration, dict[str, list[float]]]:
    """Every configuration's run seconds, idle and loaded, over the interleaved rounds."""
    samples: dict[Configuration, dict[str, list[float]]] = {config: {load: [] for load in LOADS} for config in configs}
    with tempfile.TemporaryDirectory(prefix="partflow-threading-") as folder:
        out = Path(folder) / "run"
        for layer in dict.fromkeys(config.layer for config in configs):  # fill numba's cache, untimed
            warm = next(config for config in configs if config.layer == layer)
            _run(warm, args.mesh, args.t_end, out, 0)
        for index, config, load in schedule(configs, args.rounds):
            seconds = _run(config, args.mesh, args.t_end, out, args.burners if load == "loaded" else 0)
            samples[config][load].append(seconds)
            if log:
                print(f"round {index + 1}: {config.label}, {load}: {seconds:.1f} s", file=sys.stderr, flush=True)
    return samples


def splice(text: str, section: str) -> str:
    """``text`` (a markdown report) with the section ``section`` (from its ``## `` heading to the next
    ``## `` heading) replacing the section of the same heading, or appended."""
    heading = section.splitlines()[0]
    lines = text.rstrip("\n").split("\n")
    if heading in lines:
        start = lines.index(heading)
        end = next((k for k in range(start + 1, len(lines)) if lines[k].startswith("## ")), len(lines))
        lines[start:end] = section.rstrip("\n").split("\n") + ([""] if end < len(lines) else [])
    else:
        lines += ["", *section.rstrip("\n").split("\n")]
    return "\n".join(lines) + "\n"


def as_section(report: str) -> str:
    """The report with every heading one level down (``# X`` -> ``## X``), as a section of another."""
    return "\n".join(f"#{line}" if line.startswith("#") else line for line in report.split("\n"))


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds (default 3)")
    parser.add_argument("--t-end", type=float, default=5.0, help="end time of each cavity run (default 5)")
    parser.add_argument("--mesh", type=int, default=32, help="cavity mesh (default 32)")
    parser.add_argument("--burners", type=int, default=2, help="spinning processes of a loaded run (default 2)")
    parser.add_argument("--out", type=Path, default=ROOT / "reports" / "threading.md", help="report to write")
    parser.add_argument("--benchmarks", type=Path, default=ROOT / "reports" / "benchmarks.md",
                        help="benchmark report to put the section into, where it exists")
    args = parser.parse_args(argv)
    if args.rounds < 1 or args.mesh < 2 or args.burners < 1 or not args.t_end > 0:
        parser.error("--rounds and --burners must be at least 1, --mesh at least 2, --t-end above 0")
    from partflow.thread_settings import DEFAULT_WAIT_POLICY, default_threads, usable_cores

    cores = usable_cores()
    configs = configurations(tuple(sorted({1, min(2, cores)})))
    load_before = os.getloadavg()
    layer = numba_default_layer()
    started = time.perf_counter()
    samples = measure(configs, args)
    facts = [*machine_facts(load_before, layer), f"measured in {(time.perf_counter() - started) / 60:.1f} min"]
    default = Configuration(default_threads(cores), layer, DEFAULT_WAIT_POLICY if layer == "omp" else None)
    report = render(summarise(samples), samples, facts, args, default)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(report, encoding="utf-8")
    if args.benchmarks.is_file():
        args.benchmarks.write_text(splice(args.benchmarks.read_text(encoding="utf-8"), as_section(report)),
                                   encoding="utf-8")
    print(report)
    return 0


if __name__ == "__main__":
    sys.exit(main())
