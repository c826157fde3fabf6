"""nox sessions: tests, verify (quick by default, ``-- --full`` for the seed's ranges), benchmarks, lint."""

import os
import shutil

import nox

nox.options.sessions = ["tests", "verify"]
nox.options.reuse_existing_virtualenvs = True
PYTHON = "3.11"


def _environment() -> dict[str, str]:
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    # One BLAS thread: OpenBLAS threads contend with numba's pool on small vectors. A passive OpenMP
    # wait policy: spinning idle workers of numba's omp layer slowed 2-thread MPPM steps 3-4x on the
    # shared 2-core machine (94-144 ms against 33 ms per 128^2 cavity step, benchmarks/conftest.py).
    return {"NUMBA_NUM_THREADS": os.environ.get("NUMBA_NUM_THREADS", str(cores)), "MPLBACKEND": "Agg",
            "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS", "1"),
            "OMP_WAIT_POLICY": os.environ.get("OMP_WAIT_POLICY", "PASSIVE")}


@nox.session(python=PYTHON)
def tests(session: nox.Session) -> None:
    """Unit, property and reproduction tests."""
    session.install("-e", ".[test]")
    session.run("pytest", "tests", "-q", *session.posargs, env=_environment())


@nox.session(python=PYTHON)
def verify(session: nox.Session) -> None:
    """Run every verification study and write reports/ (quick size; pass -- --full for the full ranges)."""
    session.install("-e", ".")
    session.run("partflow", "verify", *session.posargs, env=_environment())


@nox.session(python=PYTHON)
def benchmarks(session: nox.Session) -> None:
    """pytest-benchmark suite; writes reports/benchmarks.md."""
    session.install("-e", ".[test]")
    os.makedirs("reports", exist_ok=True)
    targets = session.posargs or ["benchmarks"]
    session.run("pytest", *targets, "-q", "--benchmark-json=reports/benchmarks.json",
                "--benchmark-columns=median,min,max,rounds", env=_environment())
    session.run("python", "benchmarks/report.py", "reports/benchmarks.json", "reports/benchmarks.md")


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
