"""Run registered studies, write ``reports/`` and print the PASS/FAIL summary.

Each study writes ``<out>/sections/<study>.md`` and ``<out>/sections/<study>.json``; every
report file ``<out>/<report>.md`` is then assembled from all sections present, so running a
subset of studies refreshes their sections and keeps the others. ``<out>/index.md`` links
every report and records the git revision, package versions, machine, seeds and parameters.
"""

from __future__ import annotations

import importlib
import json
import os
import pkgutil
import platform
import subprocess
import sys
import time
import traceback
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path

from tqdm import tqdm

import verification.studies
from verification.framework import STUDIES, Check, StudyContext, StudyResult

REPORT_TITLES = {
    "operators": "Particle operators: PS versus SD",
    "conduction": "Pure conduction",
    "cavity": "Lid-driven cavity",
    "step": "Backward-facing step",
    "cpm": "Characteristic particle method",
}
PACKAGES = ("partflow", "numpy", "scipy", "numba", "pandas", "matplotlib")


def load_studies() -> list[str]:
    """Import every module of ``verification.studies``; return import failures as messages."""
    failures = []
    for module in pkgutil.iter_modules(verification.studies.__path__):
        if module.name == "common":
            continue
        try:
            importlib.import_module(f"verification.studies.{module.name}")
        except Exception:  # noqa: BLE001 - an unimportable study is reported as a failed check
            failures.append(f"verification.studies.{module.name}: {traceback.format_exc(limit=3)}")
    return failures


def git_revision() -> str:
    root = Path(__file__).resolve().parent.parent
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True,
                             text=True, check=True).stdout.strip()
        # Changes under reports/ are this run's own output, not local changes to the code.
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ".",
                                ":(exclude)reports"], cwd=root, capture_output=True, text=True,
                               check=True).stdout.strip()
        return rev + ("+local changes" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def machine_description() -> dict[str, str]:
    import numba

    cpu = platform.processor() or "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = ", ".join(f"{v:.2f}" for v in os.getloadavg()) if hasattr(os, "getloadavg") else "unknown"
    return {"cpu": cpu, "cores": str(os.cpu_count()), "numba threads": str(numba.get_num_threads()),
            "load average (1, 5, 15 min)": load, "python": sys.version.split()[0],
            "platform": platform.platform()}


def package_versions() -> dict[str, str]:
    out = {}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def _write_section(out: Path, result: StudyResult, seconds: float, full: bool) -> None:
    sections = out / "sections"
    sections.mkdir(parents=True, exist_ok=True)
    mode = "full" if full else "quick"
    head = f"## {result.title}\n\n*Study `{result.name}`, {mode} size, {seconds:.1f} s, revision {git_revision()}.*\n"
    (sections / f"{result.name}.md").write_text(head + "\n" + result.markdown + "\n", encoding="utf-8")
    for key, frame in result.tables.items():
        tables = out / "tables"
        tables.mkdir(parents=True, exist_ok=True)
        frame.to_csv(tables / f"{result.name}_{key}.csv", index=False)
    summary = {"name": result.name, "report": result.report, "title": result.title, "mode": mode,
               "seconds": seconds, "revision": git_revision(),
               "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
               "parameters": {k: repr(v) for k, v in result.parameters.items()},
               "checks": [{"name": c.name, "observed": c.observed, "low": c.low, "high": c.high,
                           "passed": c.passed, "target": c.target, "why": c.why} for c in result.checks]}
    (sections / f"{result.name}.json").write_text(json.dumps(summary, indent=1), encoding="utf-8")


def _assemble(out: Path) -> list[dict]:
    sections = out / "sections"
    summaries = [json.loads(p.read_text()) for p in sorted(sections.glob("*.json"))]
    by_report: dict[str, list[dict]] = {}
    for s in summaries:
        by_report.setdefault(s["report"], []).append(s)
    for report, items in by_report.items():
        title = REPORT_TITLES.get(report, report)
        parts = [f"# {title}\n", "Generated by `nox -s verify` (`partflow verify`); see [index](index.md) for the "
                 "revision, packages and machine.\n"]
        parts += [(sections / f"{s['name']}.md").read_text(encoding="utf-8") for s in items]
        (out / f"{report}.md").write_text("\n".join(parts), encoding="utf-8")
    return summaries


def _write_index(out: Path, summaries: list[dict], import_failures: list[str]) -> None:
    lines = ["# partflow verification reports", "",
             f"Written {datetime.now(UTC).strftime('%Y-%m-%d %H:%M UTC')} at revision {git_revision()}.", "",
             "| report | study | size | checks passed | targets met | time (s) | revision |",
             "|---|---|---|---|---|---|---|"]
    for s in summaries:
        checks = [c for c in s["checks"] if not c.get("target")]
        targets = [c for c in s["checks"] if c.get("target")]
        lines.append(f"| [{s['report']}]({s['report']}.md) | {s['name']} | {s['mode']} | "
                     f"{sum(c['passed'] for c in checks)}/{len(checks)} | "
                     f"{sum(c['passed'] for c in targets)}/{len(targets)} | {s['seconds']:.1f} | {s['revision']} |")
    if (out / "benchmarks.md").exists():
        lines += ["", "Benchmarks: [benchmarks.md](benchmarks.md) (written by `nox -s benchmarks`)."]
    if (out / "peers.md").exists():
        lines += ["", "PyClaw beside partflow: [peers.md](peers.md) (written by `nox -s peers`)."]
    if (out / "full" / "index.md").exists():
        lines += ["", "Full-size results (`--full`, long runs kept from an earlier session run): "
                  "[full/index.md](full/index.md)."]
    lines += ["", "## Packages", "", "| package | version |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in package_versions().items()]
    lines += ["", "## Machine", "", "| item | value |", "|---|---|"]
    lines += [f"| {k} | {v} |" for k, v in machine_description().items()]
    lines += ["", "## Parameters and seeds", "", "| study | parameters |", "|---|---|"]
    for s in summaries:
        params = ", ".join(f"{k} = {v}" for k, v in s["parameters"].items())
        lines.append(f"| {s['name']} | {params} |")
    if import_failures:
        lines += ["", "## Studies that failed to import", ""] + [f"```\n{f}\n```" for f in import_failures]
    (out / "index.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


def run(names: list[str] | None, full: bool, out: Path) -> int:
    """Run the named studies (all when ``names`` is empty); return the process exit code."""
    import_failures = load_studies()
    unknown = [n for n in names or [] if n not in STUDIES]
    if unknown:
        print(f"unknown study name(s): {', '.join(unknown)}; known: {', '.join(sorted(STUDIES))}", file=sys.stderr)
        for failure in import_failures:
            print(f"could not import {failure}", file=sys.stderr)
        return 2
    chosen = names or list(STUDIES)
    out.mkdir(parents=True, exist_ok=True)

    def progress(items, description):
        return tqdm(items, desc=f"  {description}", leave=False, file=sys.stderr)

    ctx = StudyContext(out_dir=out, full=full, progress=progress)
    results: list[tuple[str, list[Check], str | None]] = []
    for name in tqdm(chosen, desc="studies", file=sys.stderr):
        _, function = STUDIES[name]
        start = time.perf_counter()
        try:
            result = function(ctx)
        except Exception:  # noqa: BLE001 - a crashing study is a failed check, reported with its traceback
            error = traceback.format_exc()
            results.append((name, [], error))
            report, _ = STUDIES[name]
            crashed = StudyResult(name=name, report=report, title=f"{name} (FAILED: the study raised an exception)",
                                  markdown=f"```\n{error}\n```",
                                  checks=[Check(name, "study ran to completion", 0.0, 1.0, 1.0,
                                                "a study that raises has no valid results")])
            _write_section(out, crashed, time.perf_counter() - start, full)
            continue
        _write_section(out, result, time.perf_counter() - start, full)
        results.append((name, result.checks, None))
    _write_index(out, _assemble(out), import_failures)

    passed = failed = 0
    print("\n| study | check | observed | band | result |\n|---|---|---|---|---|")
    for name, checks, error in results:
        if error is not None:
            failed += 1
            print(f"| {name} | study raised an exception | - | - | FAIL |\n{error}")
        for c in checks:
            if c.target:
                mark = "target met" if c.passed else "target NOT met"
            else:
                passed += c.passed
                failed += not c.passed
                mark = "PASS" if c.passed else "FAIL"
            print(f"| {name} | {c.name} | {c.observed:.4g} | {c.band()} | {mark} |")
    for failure in import_failures:
        failed += 1
        print(f"| (import) | {failure.splitlines()[0]} | - | - | FAIL |\n{failure}")
    print(f"\nverification checks: {passed} passed, {failed} failed")
    return 1 if failed else 0
