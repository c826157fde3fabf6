"""Command-line interface: ``partflow verify``, ``partflow studies``, ``partflow run CASE``, ``partflow
warmup`` and ``partflow --version`` (also as ``python -m partflow``). A run whose kernels are not in
numba's cache says so before its first step (:func:`partflow.kernels.compile_visibly`).

The global options ``--threads N`` and ``--wait-policy`` (before the sub-command; also
``PARTFLOW_THREADS`` and ``OMP_WAIT_POLICY``) are put into effect before numba is imported
(:mod:`partflow.thread_settings`)."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from partflow import __version__, thread_settings
from partflow.cli_common import Parser, print_error
from partflow.errors import InvalidArgumentError
from partflow.validation import check_output_directory


def _add_run_commands(run_parsers: argparse._SubParsersAction) -> None:
    """Register the cases of the solver packages that provide a CLI. A package whose commands fail to
    load is named in one line on stderr and left out, so ``partflow verify`` still gives its verdict
    (the studies of that package then fail by name)."""
    for module, function in (("partflow.cli_mppm", "add_mppm_commands"), ("partflow.cli_cpm", "add_cpm_commands"),
                             ("partflow.cli_traffic", "add_traffic_commands")):
        try:
            imported = __import__(module, fromlist=[function])
        except ModuleNotFoundError as error:
            if error.name != module:
                raise
            continue
        except Exception as error:  # noqa: BLE001 - a broken package must not hide the verdict
            reason = str(error).splitlines()[0] if str(error) else ""
            print(f"partflow: warning: the commands of {module} failed to load ({type(error).__name__}: {reason})",
                  file=sys.stderr)
            continue
        getattr(imported, function)(run_parsers)


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="partflow", description=__doc__)
    parser.add_argument("--version", action="version", version=f"partflow {__version__}")
    cores = thread_settings.usable_cores()
    parser.add_argument("--threads", metavar="N",
                        help=f"numba threads, 1 to the usable cores ({cores} here); default: "
                             f"{thread_settings.THREADS_VARIABLE}, else NUMBA_NUM_THREADS, else 1 (the best worst "
                             "case on a shared machine, reports/threading.md; more for large runs on idle cores)")
    parser.add_argument("--wait-policy", choices=tuple(thread_settings.WAIT_POLICIES),
                        help="how idle OpenMP workers of numba's omp layer wait: passive (sleep at once; the default "
                             "unless OMP_WAIT_POLICY is set), active (spin), libgomp (libgomp's own default: spin a "
                             "while, then sleep, which stalls runs when other jobs share the cores)")
    commands = parser.add_subparsers(dest="command", required=True)
    verify = commands.add_parser("verify", help="run verification studies and write reports")
    verify.add_argument("--study", action="append", default=[], metavar="NAME",
                        help="study to run (repeatable); default: all")
    verify.add_argument("--full", action="store_true", help="run the seed's full ranges (slower)")
    verify.add_argument("--out", type=Path, default=None,
                        help="output folder (default: reports, with --full reports/full)")
    verify.add_argument("--fail-fast", action="store_true",
                        help="stop after the first failing study (studies run in the order of --study)")
    verify.add_argument("--cached-only", action="store_true",
                        help="use stored long runs only: a study whose runs are missing or were computed by other "
                             "code fails as STALE instead of recomputing them")
    commands.add_parser("studies", help="list the verification studies")
    commands.add_parser("warmup", help="compile (or load from the cache) every numba kernel; report the seconds")
    run = commands.add_parser("run", help="run one case")
    _add_run_commands(run.add_subparsers(dest="case", required=True))
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    try:  # before build_parser, whose commands import numba
        thread_settings.apply(thread_settings.resolve(thread_settings.global_options(argv), os.environ))
    except InvalidArgumentError as error:
        print_error(str(error))
        return 2
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command in ("verify", "studies"):
        try:
            from partflow.verification import runner
        except ModuleNotFoundError as error:
            parser.error(f"the verification harness cannot be imported: module {error.name} is missing; "
                         "reinstall partflow")
        if args.command == "studies":
            runner.load_studies()
            for name, (report, function) in sorted(runner.STUDIES.items()):
                print(f"{name:24s} reports/{report}.md  {(function.__doc__ or '').strip().splitlines()[0]}")
            return 0
        out = args.out or (Path("reports") / "full" if args.full else Path("reports"))
        try:
            check_output_directory("--out", out)
        except InvalidArgumentError as error:
            print_error(str(error))
            return 2
        return runner.run(args.study, args.full, out, cached_only=args.cached_only, fail_fast=args.fail_fast)
    if args.command == "warmup":
        from partflow.warmup import warmup_command

        return warmup_command()
    from partflow.kernels import compile_visibly

    with compile_visibly(args.kernel_group):
        return int(args.handler(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
