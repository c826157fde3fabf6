"""Random bad numbers to every numeric flag of the CPM commands (issue 17 item 5): exit status 2 and
exactly one stderr line under ``partflow: error:`` (argparse's usage lines aside), before any computing.
Run in-process through :func:`partflow.cli.main` to stay fast."""

import contextlib
import io

from hypothesis import given, settings
from hypothesis import strategies as st

from partflow.cli import main
from partflow.cli_common import ERROR_PREFIX

NAN_INF = st.sampled_from(["nan", "inf", "-inf"])
HUGE = st.floats(1e15, 1e300).map(repr)
NEGATIVE = st.floats(-1e300, -1e-300).map(repr)
BAD_INTEGER = st.one_of(NAN_INF, HUGE, st.integers(-10**6, 3).map(str), st.integers(10**13, 10**18).map(str),
                        st.just("abc"))
#: (sub-command, flag, bad values): huge values are bad where they exceed a physical range, the
#: memory estimate or the time-step limit (a huge --closure-time is a valid, never-closing valve)
CASES = st.one_of(
    *[st.tuples(st.just(command), st.just(flag), BAD_INTEGER)
      for command in ("burgers", "shocktube", "interaction", "valve") for flag in ("--size", "--cells")],
    st.tuples(st.just("shocktube"), st.just("--t-end"), st.one_of(NAN_INF, HUGE, NEGATIVE, st.just("0"))),
    st.tuples(st.just("valve"), st.just("--t-end"), st.one_of(NAN_INF, HUGE, NEGATIVE, st.just("0"))),
    st.tuples(st.just("valve"), st.just("--v0"), st.one_of(NAN_INF, st.floats(1e151, 1e300).map(repr), NEGATIVE,
                                                           st.just("0"))),
    st.tuples(st.just("valve"), st.just("--t0"), st.one_of(NAN_INF, HUGE, NEGATIVE)),
    st.tuples(st.just("valve"), st.just("--closure-time"), st.one_of(NAN_INF, NEGATIVE)),
    st.tuples(st.just("shocktube"), st.sampled_from(range(4)),
              st.one_of(NAN_INF, st.floats(100.5, 1e300).map(repr), st.floats(-1e300, -100.5).map(repr))),
)


@settings(max_examples=80, deadline=None)
@given(case=CASES)
def test_bad_numbers_give_status_2_and_one_error_line(case, tmp_path_factory):
    command, flag, value = case
    if isinstance(flag, int):  # one of the four --states values
        states = ["1", "0", "1", "0"]
        states[flag] = value
        argv = ["run", command, "--states", *states]
    else:
        argv = ["run", command, f"{flag}={value}"]
    out = tmp_path_factory.mktemp("o") / "run"
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
        try:
            status = main([*argv, "--out", str(out)])
        except SystemExit as stop:  # argparse's own errors
            status = stop.code
    lines = stderr.getvalue().splitlines()
    errors = [line for line in lines if line.startswith(ERROR_PREFIX)]
    assert status == 2, (argv, lines)
    assert len(errors) == 1, (argv, lines)
    assert all(line.startswith(("usage:", " ", ERROR_PREFIX)) for line in lines), (argv, lines)
    assert not out.exists()
