"""Mutation test of the harness (issue 16, build item 10): ``nox -s mutants``.

Each :class:`Mutant` of :data:`CATALOGUE` is a plausible solver defect: one exact snippet of the
source and its replacement. Per mutant the runner copies :data:`COPIED` (no ``.nox``, ``runs``,
``reports``) into a temporary directory, applies the patch (a snippet that does not occur exactly
once makes the mutant STALE, a harness failure), runs the quick ``partflow verify --out
<copy>/reports`` there in a subprocess with ``PYTHONPATH`` at the copy, and reads the failed checks
and targets from ``<copy>/reports/sections/*.json``.

An unmutated *control* runs first (``--no-control`` skips it). A mutant is KILLED when its verify
exits non-zero and fails something the control passed (a check, a target, a study); TIMED OUT when
the verify ran past ``--timeout`` (reported apart, not a kill); else it SURVIVES. Mutant copies are
made from the control's, so they reuse its compiled kernels (a mutated ``impl/`` file recompiles them
all, :mod:`partflow.kernel_cache`). The catalogue is :mod:`partflow.verification.mutant_catalogue`. The
report (rewritten after each mutant) gives each mutant, what caught it, its wall time and the kill rate;
the exit code is non-zero when a mutant survives or is stale.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

from partflow.verification.mutant_catalogue import CATALOGUE, Mutant

ROOT = Path(__file__).resolve().parent.parent
#: What a copy holds: the package, the harness, its reference data and the project file.
COPIED = ("src", "verification", "reference_data", "pyproject.toml")
KILLED, SURVIVED, STALE, TIMED_OUT = "KILLED", "SURVIVED", "STALE", "TIMED OUT"


@dataclass
class Outcome:
    """What one run gave: ``failures`` are ``"study: check"`` labels of what failed (checks and
    targets outside their bands, crashed studies, studies without checks, a time-out)."""

    name: str
    status: str
    exit_code: int | None
    failures: list[str] = field(default_factory=list)
    caught_by: list[str] = field(default_factory=list)
    seconds: float = 0.0

    @property
    def evidence(self) -> list[str]:
        """What caught a killed mutant, why a stale or timed-out one is; nothing for a survivor."""
        return {KILLED: self.caught_by, STALE: self.failures, TIMED_OUT: self.caught_by}.get(self.status, [])


Command = Callable[[Path, Path, Sequence[str]], list[str]]


def verify_command(copy: Path, reports: Path, studies: Sequence[str]) -> list[str]:
    """``partflow verify --out reports [--study NAME]...`` run from the copy's own sources."""
    return [sys.executable, "-m", "partflow.cli", "verify", "--out", str(reports),
            *(arg for study in studies for arg in ("--study", study))]


def fail_fast_command(copy: Path, reports: Path, studies: Sequence[str]) -> list[str]:
    """:func:`verify_command` with ``--fail-fast``: the verify stops after the first failing study (a
    passing run, the control's, runs every study)."""
    return [*verify_command(copy, reports, studies), "--fail-fast"]


def occurrences(root: Path, mutant: Mutant) -> int:
    """How often the mutant's snippet occurs in its file under ``root`` (0 if the file is missing)."""
    path = root / mutant.path
    return path.read_text(encoding="utf-8").count(mutant.snippet) if path.is_file() else 0


def apply_mutant(root: Path, mutant: Mutant) -> bool:
    """Patch the tree at ``root`` in place; False (nothing changed) unless the snippet occurs once."""
    if occurrences(root, mutant) != 1:
        return False
    path = root / mutant.path
    path.write_text(path.read_text(encoding="utf-8").replace(mutant.snippet, mutant.replacement), encoding="utf-8")
    return True


def copy_tree(source: Path, target: Path, paths: Sequence[str] = COPIED) -> None:
    """Copy ``paths`` of ``source`` into ``target``, keeping modification times (so numba reuses the
    kernels compiled in ``source``); missing paths are skipped."""
    target.mkdir(parents=True, exist_ok=True)
    for name in paths:
        item = source / name
        if item.is_dir():
            shutil.copytree(item, target / name, ignore=shutil.ignore_patterns(".pytest_cache", "*.egg-info"))
        elif item.is_file():
            shutil.copy2(item, target / name)


def failed_entries(reports: Path) -> list[str]:
    """``"study: check"`` for every failed check or target in ``reports/sections/*.json``, and
    ``"study: (no check)"`` for a study that returned none."""
    out = []
    for path in sorted((reports / "sections").glob("*.json")):
        summary = json.loads(path.read_text(encoding="utf-8"))
        counted = [c for c in summary["checks"] if c.get("kind", "check") != "observation"]
        out += [f"{summary['name']}: {c['name']}" for c in counted if not c["passed"]]
        if not counted:
            out.append(f"{summary['name']}: (no check)")
    return out


def run_verify(copy: Path, studies: Sequence[str], timeout: float, command: Command = verify_command,
               ) -> tuple[int | None, list[str], float, str]:
    """Run ``command`` in ``copy`` with ``PYTHONPATH`` at the copy; returns ``(exit code or None on a
    time-out, failed entries, wall seconds, last lines of the output)``."""
    reports = copy / "reports"
    start = time.perf_counter()
    try:
        done = subprocess.run(command(copy, reports, studies), cwd=copy, env=_environment(copy), capture_output=True,
                              text=True, timeout=timeout)
        code, output = done.returncode, done.stdout + done.stderr
    except subprocess.TimeoutExpired as expired:
        code, output = None, f"timed out after {timeout:g} s\n{expired.stdout or ''}"
    seconds = time.perf_counter() - start
    failures = failed_entries(reports)
    if code is None:
        failures.append(f"(timed out after {timeout:g} s)")
    elif code != 0 and not failures:
        failures.append(f"(exit code {code} without a failed check)")
    return code, failures, seconds, str(output)[-2000:]


def _environment(copy: Path) -> dict[str, str]:
    """This process's environment (numba threads included) with ``PYTHONPATH`` at the copy."""
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(copy / "src"), str(copy)]), "MPLBACKEND": "Agg"}


def _imports_from(copy: Path) -> bool:
    """Whether a python with the copy's ``PYTHONPATH`` imports partflow and the harness from the copy."""
    probe = "import partflow.verification; print(partflow.__file__); print(partflow.verification.__file__)"
    done = subprocess.run([sys.executable, "-c", probe], cwd=copy, env=_environment(copy), capture_output=True,
                          text=True)
    return done.returncode == 0 and all(Path(line).resolve().is_relative_to(copy.resolve())
                                        for line in done.stdout.split())


def judge(mutant: Mutant, code: int | None, failures: list[str], control: Outcome | None) -> tuple[str, list[str]]:
    """``(KILLED, SURVIVED or TIMED OUT, what caught it)``: killed by a non-zero exit with a failure the
    control lacks; a verify that ran out of time is reported apart (no check caught it), not as a kill."""
    baseline = set(control.failures) if control is not None else set()
    caught = [f for f in failures if f not in baseline]
    if code is None:
        return TIMED_OUT, caught
    return (KILLED if code != 0 and caught else SURVIVED), caught


def run_mutant(mutant: Mutant, base: Path, work: Path, studies: Sequence[str], timeout: float,
               control: Outcome | None, command: Command = verify_command, keep: Path | None = None) -> Outcome:
    """Copy ``base`` into ``work``, apply ``mutant`` and run the verify there (its report sections kept
    under ``keep/<name>`` if given)."""
    copy_tree(base, work)
    if not apply_mutant(work, mutant):
        return Outcome(mutant.name, STALE, None, [f"snippet occurs {occurrences(work, mutant)} times in "
                                                  f"{mutant.path} (exactly once needed)"])
    code, failures, seconds, _ = run_verify(work, studies, timeout, command)
    _keep_sections(work, keep, mutant.name)
    status, caught = judge(mutant, code, failures, control)
    return Outcome(mutant.name, status, code, failures, caught, seconds)


def _keep_sections(copy: Path, keep: Path | None, name: str) -> None:
    if keep is not None and (copy / "reports" / "sections").is_dir():
        shutil.copytree(copy / "reports" / "sections", keep / name, dirs_exist_ok=True)


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def write_report(path: Path, mutants: Sequence[Mutant], outcomes: dict[str, Outcome], control: Outcome | None,
                 scope: str, started: str, invocation: str) -> None:
    """``reports/mutants.md``: the kill rate, the control, and a row per mutant (pending ones marked)."""
    done = [outcomes[m.name] for m in mutants if m.name in outcomes]
    killed = sum(o.status == KILLED for o in done)
    lines = ["# Mutation test of the harness", "",
             "Generated by `nox -s mutants` (`python -m partflow.verification.mutants`). Each mutant is a small "
             "patch to the solver in a temporary copy of the tree, where the quick `partflow verify` runs; it is "
             "killed when the verify exits non-zero and fails a check, target or study that the unmutated control "
             "passed.",
             "",
             f"Command: `{invocation}`; started {started}; "
             f"verify scope: {scope}; numba threads: "
             f"{os.environ.get('NUMBA_NUM_THREADS', 'default')}.", "",
             f"**Kill rate: {killed} of {len(done)} run ({len(mutants)} in the selection)"
             + (f", {100.0 * killed / len(done):.0f} %" if done else "") + ".**", ""]
    if control is None:
        lines += ["No control run (`--no-control`): a mutant is killed when its verify exits non-zero.", ""]
    else:
        state = "passed" if control.exit_code == 0 else f"exited {control.exit_code}"
        lines += [f"Control (unmutated copy): {state} in {control.seconds:.0f} s"
                  + (f"; its failures (not counted against mutants): {_cell('; '.join(control.failures))}"
                     if control.failures else "") + ".", ""]
    lines += ["| mutant | file | defect | result | exit | caught by | wall time (s) |", "|---|---|---|---|---|---|---|"]
    for m in mutants:
        o = outcomes.get(m.name)
        if o is None:
            lines.append(f"| {m.name} | `{m.path}` | {_cell(m.description)} | pending | - | - | - |")
            continue
        caught = "; ".join(o.evidence) or "-"
        lines.append(f"| {m.name} | `{m.path}` | {_cell(m.description)} | **{o.status}** | "
                     f"{'-' if o.exit_code is None else o.exit_code} | {_cell(caught)} | {o.seconds:.0f} |")
    lines += ["", "## Patches", ""]
    lines += [f"- `{m.name}` in `{m.path}`: `{m.snippet}` -> `{m.replacement}`" for m in mutants]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def run_catalogue(mutants: Sequence[Mutant], *, source: Path = ROOT, studies: Sequence[str] = (),
                  first: bool = False, out: Path, jobs: int = 1, timeout: float = 3600.0, control: bool = True,
                  command: Command = verify_command, log: Callable[[str], None] = print,
                  keep: Path | None = None, invocation: str = "python -m partflow.verification.mutants") -> int:
    """Run the control and the mutants; write ``out``; return 1 if a mutant survives or is stale, else 0."""
    from partflow.provenance import git_revision

    started = (f"{datetime.now(UTC).strftime('%Y-%m-%d %H:%M UTC')} at revision "
               f"{git_revision(source, exclude=('reports',))} of the mutated tree")
    scope = ("each mutant's first studies" if first else
             ", ".join(studies) if studies else "the whole quick verify") + (
        ", stopping at the first failing study (`--fail-fast`: the checks listed are that study's)"
        if command is fail_fast_command else "")
    outcomes: dict[str, Outcome] = {}
    with tempfile.TemporaryDirectory(prefix="partflow-mutants-") as scratch:
        base = Path(scratch) / "control"
        copy_tree(source, base)
        if command in (verify_command, fail_fast_command) and not _imports_from(base):
            log(f"the copy's python does not import partflow from {base / 'src'}; check PYTHONPATH handling")
            return 2
        reference = None
        if control:
            union = sorted({s for m in mutants for s in m.first}) if first else list(studies)
            code, failures, seconds, tail = run_verify(base, union, timeout, command)
            _keep_sections(base, keep, "control")
            if code not in (0, 1):
                log(f"control verify failed to run (exit {code}):\n{tail}")
                return 2
            reference = Outcome("control", "control", code, failures, [], seconds)
            log(f"control: exit {code}, {seconds:.0f} s" + (f", failing {'; '.join(failures)}" if failures else ""))
        write_report(out, mutants, outcomes, reference, scope, started, invocation)

        def one(index: int, mutant: Mutant) -> Outcome:
            chosen = mutant.first if first else studies
            result = run_mutant(mutant, base, Path(scratch) / f"m{index:02d}_{mutant.name}", chosen, timeout,
                                reference, command, keep)
            shutil.rmtree(Path(scratch) / f"m{index:02d}_{mutant.name}", ignore_errors=True)
            return result

        with ThreadPoolExecutor(max_workers=jobs) as pool:
            futures = [pool.submit(one, k, m) for k, m in enumerate(mutants)]
            for mutant, future in zip(mutants, futures, strict=True):
                result = future.result()
                outcomes[mutant.name] = result
                log(f"{mutant.name}: {result.status} ({result.seconds:.0f} s) {'; '.join(result.evidence)}")
                write_report(out, mutants, outcomes, reference, scope, started, invocation)
    bad = [o for o in outcomes.values() if o.status != KILLED]
    log(f"mutants: {len(outcomes) - len(bad)} of {len(outcomes)} killed"
        + (f"; not killed: {', '.join(f'{o.name} ({o.status})' for o in bad)}" if bad else "") + f"; report {out}")
    return 1 if bad else 0


class _Parser(argparse.ArgumentParser):
    """Argument errors as one line (no usage block)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="python -m partflow.verification.mutants", description=__doc__.split("\n\n")[0])
    parser.add_argument("--mutant", action="append", default=[], metavar="NAME",
                        help="mutant to run (repeatable; run in this order)")
    parser.add_argument("--study", action="append", default=[], metavar="NAME",
                        help="study passed to verify (repeatable; default: the whole quick verify)")
    parser.add_argument("--first", action="store_true", help="run each mutant with the studies that should catch it")
    parser.add_argument("--list", action="store_true", help="list the catalogue and exit")
    parser.add_argument("--out", type=Path, default=ROOT / "reports" / "mutants.md", help="report file")
    parser.add_argument("--jobs", type=int, default=1, help="mutants run at the same time (default 1)")
    parser.add_argument("--timeout", type=float, default=3600.0, help="seconds per verify run (default 3600)")
    parser.add_argument("--keep", type=Path, metavar="DIR",
                        help="keep each run's report sections (JSON, Markdown) under DIR/<mutant>")
    parser.add_argument("--no-control", action="store_true", help="skip the control run of the unmutated tree")
    parser.add_argument("--fail-fast", action="store_true",
                        help="each mutant's verify stops at its first failing study (the control runs them all)")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser.parse_args(argv)
    names = [m.name for m in CATALOGUE]
    unknown = [n for n in args.mutant if n not in names]
    if unknown:
        parser.error(f"--mutant {', '.join(unknown)} is not in the catalogue; known: {', '.join(names)}")
    if args.jobs < 1:
        parser.error(f"--jobs = {args.jobs} is outside the allowed range [1, inf)")
    if not args.timeout > 0:
        parser.error(f"--timeout = {args.timeout:g} is outside the allowed range (0, inf)")
    if args.first and args.study:
        parser.error("--first and --study exclude each other")
    if args.study:
        from partflow.verification.framework import STUDIES
        from partflow.verification.runner import load_studies

        load_studies()
        bad = [s for s in args.study if s not in STUDIES]
        if bad:
            parser.error(f"--study {', '.join(bad)} is not a study; known: {', '.join(sorted(STUDIES))}")
    by_name = {m.name: m for m in CATALOGUE}
    chosen = [by_name[n] for n in dict.fromkeys(args.mutant)] if args.mutant else list(CATALOGUE)
    if args.list:
        for m in chosen:
            print(f"{m.name:28s} {m.path}: {m.description}")
        return 0
    return run_catalogue(chosen, studies=args.study, first=args.first, out=args.out, jobs=args.jobs,
                         timeout=args.timeout, control=not args.no_control, keep=args.keep,
                         command=fail_fast_command if args.fail_fast else verify_command,
                         invocation=" ".join([parser.prog, *argv]))


if __name__ == "__main__":
    sys.exit(main())
