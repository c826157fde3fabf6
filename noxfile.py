"""nox sessions: tests (on every installed Python of 3.11-3.13), verify (quick by default, ``-- --full`` for
the seed's ranges), mutants, benchmarks, threading, lint, docs."""

import os
import shutil
import sys

import nox

nox.options.sessions = ["tests", "verify"]
nox.options.reuse_existing_virtualenvs = True
# A Python of PYTHONS that is not installed is skipped, not failed (nox's default fails under CI=true).
nox.options.error_on_missing_interpreters = False
PYTHONS = ["3.11", "3.12", "3.13"]


def _first_installed_python() -> str:
    """The first of :data:`PYTHONS` on PATH (else the version of the Python running nox): the one
    interpreter of the sessions whose results do not depend on the Python version."""
    for version in PYTHONS:
        if shutil.which(f"python{version}"):
            return version
    return f"{sys.version_info.major}.{sys.version_info.minor}"


PYTHON = _first_installed_python()


def _environment(wait_policy: str | None = "PASSIVE") -> dict[str, str]:
    """Thread settings of a session, those the ``partflow`` command chooses by itself
    (``partflow.thread_settings``) made explicit for the sessions that run numba inside pytest:
    numba threads = PARTFLOW_THREADS, else NUMBA_NUM_THREADS, else the cores we may use; one BLAS
    thread (OpenBLAS threads contend with numba's pool on small vectors); and the OpenMP wait policy
    of numba's workers: the environment's, else ``wait_policy`` (None: libgomp's default, spin for a
    while and then sleep, which stalls runs when other jobs share the cores)."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    threads = os.environ.get("PARTFLOW_THREADS") or os.environ.get("NUMBA_NUM_THREADS") or str(cores)
    env = {"NUMBA_NUM_THREADS": threads, "MPLBACKEND": "Agg",
           "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS", "1")}
    policy = os.environ.get("OMP_WAIT_POLICY") or wait_policy
    if policy is not None:
        env["OMP_WAIT_POLICY"] = policy
    return env


@nox.session(python=PYTHONS)
def tests(session: nox.Session) -> None:
    """Unit, property and reproduction tests, on each installed Python of :data:`PYTHONS`."""
    session.install("-e", ".[test]")
    session.run("pytest", "tests", "-q", *session.posargs, env=_environment())


@nox.session(python=PYTHON)
def verify(session: nox.Session) -> None:
    """Run every verification study and write reports/ (quick size; pass -- --full for the full ranges)."""
    session.install("-e", ".")
    session.run("partflow", "verify", *session.posargs, env=_environment())


@nox.session(python=PYTHON)
def mutants(session: nox.Session) -> None:
    """Mutation test of the harness: each catalogued solver defect is applied to a temporary copy of the
    tree, where the quick verify must fail; writes reports/mutants.md (``-- --list``, ``-- --mutant NAME``)."""
    session.install("-e", ".")
    session.run("python", "-m", "partflow.verification.mutants", *session.posargs, env=_environment())


@nox.session(python=PYTHON)
def benchmarks(session: nox.Session) -> None:
    """pytest-benchmark suite; writes reports/benchmarks.md.

    The suite runs with libgomp's default wait policy (``partflow --wait-policy libgomp``), then the MPPM
    full steps once more with sleeping workers (``OMP_WAIT_POLICY=PASSIVE``, what ``partflow run`` and the
    tests and verify sessions use, the safer choice when other jobs share the cores); the report shows
    both, and the threading table of ``benchmarks/threading_table.py`` where ``reports/threading.md`` exists."""
    session.install("-e", ".[test]")
    os.makedirs("reports", exist_ok=True)
    targets = session.posargs or ["benchmarks"]
    columns = "--benchmark-columns=median,min,max,rounds"
    session.run("pytest", *targets, "-q", "--benchmark-json=reports/benchmarks.json", columns,
                env=_environment(wait_policy=None))
    extra = []
    if not os.environ.get("OMP_WAIT_POLICY") and not session.posargs:
        session.run("pytest", "benchmarks/test_mppm_benchmarks.py", "-q", "-k", "full_step",
                    "--benchmark-json=reports/benchmarks_passive.json", columns, env=_environment())
        extra.append("reports/benchmarks_passive.json")
    session.run("python", "benchmarks/report.py", "reports/benchmarks.json", "reports/benchmarks.md", *extra)


@nox.session(python=PYTHON)
def threading(session: nox.Session) -> None:
    """``partflow run cavity`` under each thread configuration, idle and beside spinning processes
    (benchmarks/threading_table.py); writes reports/threading.md and its section of reports/benchmarks.md.
    Run it on an otherwise quiet machine (``-- --rounds 1 --t-end 1`` for a quick look)."""
    session.install("-e", ".")
    session.run("python", "benchmarks/threading_table.py", *session.posargs, env={"MPLBACKEND": "Agg"})


@nox.session(python=PYTHON)
def peers(session: nox.Session) -> None:
    """Optional: PyClaw (Clawpack, built from source with gfortran) beside partflow; writes reports/peers.md."""
    if shutil.which("gfortran") is None:
        if shutil.which("apt-get") and hasattr(os, "geteuid") and os.geteuid() == 0:
            session.run("apt-get", "update", "-qq", external=True)
            session.run("apt-get", "install", "-y", "-qq", "gfortran", external=True)
        else:
            session.error("Clawpack builds with gfortran: install it first (Debian: apt-get install gfortran)")
    session.install("-e", ".")
    session.install("clawpack")
    os.makedirs("reports", exist_ok=True)
    session.run("python", "benchmarks/peers_pyclaw.py", "reports/peers.md", env=_environment())


@nox.session(python=PYTHON)
def lint(session: nox.Session) -> None:
    """ruff over the package, the harness, the tests and the benchmarks."""
    session.install("ruff")
    session.run("ruff", "check", "src", "verification", "tests", "benchmarks", "noxfile.py")


@nox.session(python=PYTHON)
def docs(session: nox.Session) -> None:
    """The documentation site in docs/_build/html (Sphinx: getting started, the studies and their reports, the
    API reference from the docstrings); any warning fails the build."""
    session.install("-e", ".[docs]")
    session.run("sphinx-build", "-W", "--keep-going", "-b", "html", "docs", "docs/_build/html", *session.posargs,
                env={"MPLBACKEND": "Agg", "NUMBA_NUM_THREADS": "1"})
