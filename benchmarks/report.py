"""Turn pytest-benchmark JSON into reports/benchmarks.md (medians, rates and the SD/PS cost ratios).

Usage: python benchmarks/report.py reports/benchmarks.json reports/benchmarks.md [MORE.json ...]

Further JSON files (the full steps rerun under another OpenMP wait policy) add their full-step rows
to the particle-steps table. The threading table (``reports/threading.md``, written by
``benchmarks/threading_table.py``) is included as a section where it exists.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import sys
from collections import defaultdict
from datetime import UTC, datetime
from pathlib import Path

from threading_table import as_section

THREADING_REPORT = Path("reports") / "threading.md"


def _machine(data: dict) -> list[str]:
    info = data.get("machine_info", {})
    cpu = info.get("cpu", {}).get("brand_raw", platform.processor())
    load = ", ".join(f"{v:.2f}" for v in os.getloadavg())
    commit = data.get("commit_info", {})
    return [f"- machine: {cpu}, {os.cpu_count()} cores, {platform.platform()}",
            f"- python {info.get('python_version', platform.python_version())}; load average at report time: {load}",
            f"- git revision: {commit.get('id', 'unknown')[:10]}{' (dirty)' if commit.get('dirty') else ''}",
            f"- written {datetime.now(UTC).strftime('%Y-%m-%d %H:%M UTC')}"]


def _method_of(row: dict) -> str:
    """The particle method ("ps" or "sd") of a benchmark row, from its ``extra_info`` or else its test id
    (the face-interpolation benchmarks keep their interpolation method under "method")."""
    ids = row["name"].split("[")[1].rstrip("]").split("-") if "[" in row["name"] else []
    return next((m for m in (row["extra_info"].get("method"), *ids) if m in ("ps", "sd")), "")


def _ratio_section(rows: list[dict]) -> list[str]:
    """SD/PS cost ratios and SD rates from the operator benchmarks."""
    key = defaultdict(dict)
    for r in rows:
        extra = r["extra_info"]
        if extra.get("operation") == "laplacian assembly + 1 application":
            key[(extra["particles"], extra["threads"])][extra["method"]] = r["stats"]["median"]
    if not key:
        return []
    lines = ["## SD versus PS: Laplacian assembly (neighbour search included) plus one application", "",
             "Target: SD within 1.5x of PS (the seed's CPU-time table has SD 28x slower than PS); "
             "SD assembly at >= 1 M particles per second per core.", "",
             "| particles | threads | PS median (s) | SD median (s) | SD/PS | SD M particles/s "
             "| SD M particles/s/thread |",
             "|---|---|---|---|---|---|---|"]
    for (n, t), m in sorted(key.items()):
        if "ps" in m and "sd" in m:
            rate = n / m["sd"] / 1e6
            lines.append(f"| {n} | {t} | {m['ps']:.4g} | {m['sd']:.4g} | {m['sd'] / m['ps']:.2f} | {rate:.2f} | "
                         f"{rate / t:.2f} |")
    cavity: dict[int, dict[str, float]] = defaultdict(dict)
    for r in rows:
        if r["name"].split("[")[0] == "test_diffusion_operator":
            cavity[int(r["extra_info"].get("threads", 1))][_method_of(r)] = r["stats"]["median"]
    ratios = [f"{t} thread{'s' if t > 1 else ''}: PS {1e3 * m['ps']:.2f} ms, SD {1e3 * m['sd']:.2f} ms, "
              f"SD/PS {m['sd'] / m['ps']:.2f}" for t, m in sorted(cavity.items()) if {"ps", "sd"} <= set(m)]
    if ratios:
        lines += ["", "The seed's quantity, the diffusion operator of a step (assembly of the Laplacian of the "
                  "moved cloud plus the semi-implicit solve, 128^2 cavity at Re 1000, benchmark "
                  "test_diffusion_operator): " + "; ".join(ratios) + "."]
    return lines + [""]


FULL_STEPS = ("test_full_step", "test_step_full_step")


def _pooled_full_steps(rows: list[dict]) -> list[dict]:
    """The full-step benchmarks with their blocks pooled: one entry per benchmark, method, thread
    count and OpenMP wait policy, in first-seen order, with the rounds of all its blocks."""
    pooled: dict[tuple, dict] = {}
    for r in rows:
        base = r["name"].split("[")[0]
        if base not in FULL_STEPS:
            continue
        extra, stats = r["extra_info"], r["stats"]
        method = _method_of(r)
        threads = int(extra.get("threads", 1))
        name = f"{base}[{method}-threads{threads}]"
        key = (name, extra.get("omp_wait_policy", ""))
        entry = pooled.setdefault(key, {"name": name, "base": base, "method": method, "extra": extra,
                                        "data": [], "block_medians": []})
        # --benchmark-json keeps every round; a file saved without them contributes its median and min
        entry["data"] += stats.get("data") or [stats["median"], stats["min"]]
        entry["block_medians"].append(stats["median"])
    for entry in pooled.values():
        entry["median"], entry["min"] = statistics.median(entry["data"]), min(entry["data"])
    return list(pooled.values())


def _step_rate_section(rows: list[dict]) -> list[str]:
    """MPPM particle-steps per second of the full-step benchmarks (cavity 128^2 and the step), per
    OpenMP wait policy."""
    full = _pooled_full_steps(rows)
    if not full:
        return []
    lines = ["## MPPM: particle-steps per second of a full step", "",
             "Target (issues 3 and 4): >= 1 M particle-steps per second on 2 cores with about 30 neighbours. "
             "'default': libgomp's wait policy (idle numba workers spin for a while, then sleep; `partflow "
             "--wait-policy libgomp`); 'PASSIVE': workers sleep at once, what `partflow run` and the tests and "
             "verify sessions get, the safer choice when other jobs share the cores (the threading table "
             "below)."
             + (" Each configuration runs in blocks interleaved with the others (every method and thread count "
                "of a block before the next block, each block on a fresh copy of the same evolved cloud), so a "
                "slow stretch of the shared host slows all of them alike; the median and the fastest round pool "
                "the rounds of all blocks, and the block medians show the spread."
                if any(len(entry["block_medians"]) > 1 for entry in full) else ""), "",
             "| benchmark | OpenMP wait policy | particles | threads | rounds | median (s) | min (s) "
             "| M particle-steps/s (median) | (fastest round) | block medians (ms) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for entry in full:
        extra, n = entry["extra"], entry["extra"]["particles"]
        blocks = ", ".join(f"{1e3 * m:.1f}" for m in entry["block_medians"])
        lines.append(f"| {entry['name']} | {extra.get('omp_wait_policy', '')} | {n} | {extra.get('threads', 1)} | "
                     f"{len(entry['data'])} | {entry['median']:.4g} | {entry['min']:.4g} | "
                     f"{n / entry['median'] / 1e6:.3f} | {n / entry['min'] / 1e6:.3f} | {blocks} |")
    return lines + [""]


#: The parts of a cavity step that have their own benchmark, in the order of a step.
STEP_PARTS = (("test_laplacian_assembly", "Laplacian assembly (neighbour search included)"),
              ("test_semi_implicit_solve", "semi-implicit diffusion solve"),
              ("test_face_interpolation", "face interpolation (weighted)"),
              ("test_pressure_solve", "pressure solve and face correction"),
              ("test_particle_management", "particle management (with the quadratic refill)"))


def _step_parts_section(rows: list[dict]) -> list[str]:
    """Where the time of a 128^2 cavity step goes: each part's median beside the full step's, at 1 and
    2 threads, and the remainder (the step's own array work, cell lists, time step, checks)."""
    medians: dict[tuple[str, str, int], float] = {}
    for r in rows:
        base, extra = r["name"].split("[")[0], r["extra_info"]
        if base in FULL_STEPS or (base == "test_face_interpolation" and extra.get("method") != "weighted"):
            continue
        medians[base, _method_of(r), int(extra.get("threads", 1))] = r["stats"]["median"]
    for entry in _pooled_full_steps(rows):
        medians[entry["base"], entry["method"], int(entry["extra"].get("threads", 1))] = entry["median"]
    lines = []
    for method in ("sd", "ps"):
        if ("test_full_step", method, 1) not in medians or ("test_full_step", method, 2) not in medians:
            continue
        if not lines:
            lines = ["## MPPM: where the time of a cavity step goes", "",
                     "Medians of the part benchmarks (same evolved 128^2 cloud, same run) against the full step; "
                     "the pressure solve runs on one thread. 'rest' is the step minus its parts: the step's own "
                     "array work, cell lists, time step and checks, all serial. Each part is timed on its own, "
                     "so on this shared machine 'rest' carries the noise of all of them and can come out "
                     "negative; compare a part's 1- and 2-thread times rather than the shares.", ""]
        lines += [f"**{method.upper()}**", "", "| part | 1 thread (ms) | share | 2 threads (ms) | share | speed-up |",
                  "|---|---|---|---|---|---|"]
        total = {t: medians["test_full_step", method, t] for t in (1, 2)}
        rest = dict(total)
        for name, label in STEP_PARTS:
            part = {t: medians.get((name, method, t), medians.get((name, method, 1))) for t in (1, 2)}
            if part[1] is None:
                continue
            for t in (1, 2):
                rest[t] -= part[t]
            lines.append(f"| {label} | {1e3 * part[1]:.2f} | {part[1] / total[1]:.0%} | {1e3 * part[2]:.2f} | "
                         f"{part[2] / total[2]:.0%} | {part[1] / part[2]:.2f} |")
        lines.append(f"| rest | {1e3 * rest[1]:.2f} | {rest[1] / total[1]:.0%} | {1e3 * rest[2]:.2f} | "
                     f"{rest[2] / total[2]:.0%} | {rest[1] / rest[2]:.2f} |")
        lines += [f"| full step | {1e3 * total[1]:.2f} | 100% | {1e3 * total[2]:.2f} | 100% | "
                  f"{total[1] / total[2]:.2f} |", ""]
    return lines


def render(data: dict, reruns: tuple[dict, ...] = ()) -> str:
    rows = data["benchmarks"]
    lines = ["# Benchmarks", "", "Generated by `nox -s benchmarks` (pytest-benchmark). Medians over the rounds "
             "shown; this machine class is shared and noisy, so compare ratios measured in the same run.", ""]
    lines += _machine(data) + [""]
    lines += _ratio_section(rows)
    lines += _step_rate_section(rows + [r for rerun in reruns for r in rerun["benchmarks"]])
    lines += _step_parts_section(rows)
    groups: dict[str, list[dict]] = defaultdict(list)
    for r in rows:
        if r["name"].split("[")[0] not in FULL_STEPS:  # pooled over their blocks in the table above
            groups[r["fullname"].split("::")[0]].append(r)
    for module, items in groups.items():
        lines += [f"## {module}", "", "| benchmark | median (s) | min (s) | rounds | details |",
                  "|---|---|---|---|---|"]
        for r in items:
            extra = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                              for k, v in r["extra_info"].items())
            s = r["stats"]
            lines.append(f"| {r['name']} | {s['median']:.4g} | {s['min']:.4g} | {s['rounds']} | {extra} |")
        lines.append("")
    for size, section in (("full size, `partflow verify --full --out reports/full`", "reports/full/sections"),
                          ("quick size, `nox -s verify`", "reports/sections")):
        cavity = Path(section) / "cavity_cpu_time.md"
        if cavity.exists():
            lines += [f"## Cavity: CPU time of the diffusion operator ({size}, study cavity_cpu_time)", "",
                      cavity.read_text(encoding="utf-8").split("\n", 1)[1], ""]
    if THREADING_REPORT.exists():
        lines += [as_section(THREADING_REPORT.read_text(encoding="utf-8"))]
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    data = json.loads(Path(argv[1]).read_text())
    reruns = tuple(json.loads(Path(name).read_text()) for name in argv[3:])
    Path(argv[2]).write_text(render(data, reruns), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
