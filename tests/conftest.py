"""Shared test settings (hypothesis profiles with no deadline: numba kernels compile on first call) and the
resume-equals-uninterrupted check of the MPPM cases.

The default profile is derandomized: every run of the suite (CI included) draws the same examples, so a
verdict is reproducible. ``PARTFLOW_HYPOTHESIS=explore`` draws new random examples each run (and keeps
the failures it finds in ``.hypothesis``), for hunting the edge cases a fixed draw misses."""

import os

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile("partflow", deadline=None, max_examples=40, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("explore", deadline=None, max_examples=40, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("explore" if os.environ.get("PARTFLOW_HYPOTHESIS") == "explore" else "partflow")


class Killed(Exception):
    """Raised by a callback to simulate a run killed mid-way."""


def _assert_resume_matches_uninterrupted(make, t_end, checkpoint, kill_at=13, every=5):
    """Run ``make()``'s (stepper, state) to ``t_end`` once straight through and once killed at step
    ``kill_at`` and resumed from the checkpoint of step ``every * (kill_at // every)``: the final
    fields must be bit-identical."""
    import numpy as np

    from partflow.mppm.controller import load_state, run

    stepper, state = make()
    reference = run(stepper, state, t_end)
    stepper, state = make()

    def kill(current):
        if current.step == kill_at:
            raise Killed

    with pytest.raises(Killed):
        run(stepper, state, t_end, checkpoint_path=checkpoint, checkpoint_every=every, callback=kill)
    resumed, _ = load_state(checkpoint)
    assert resumed.step == every * (kill_at // every)
    stepper, _ = make()
    run(stepper, resumed, t_end)
    assert resumed.step == reference.step and resumed.time == reference.time
    for name in ("positions", "velocities", "u_face", "v_face", "pressure"):
        assert np.array_equal(getattr(resumed, name), getattr(reference, name)), name


@pytest.fixture
def resume_matches_uninterrupted():
    """The check ``(make, t_end, checkpoint) -> None`` of :func:`_assert_resume_matches_uninterrupted`."""
    return _assert_resume_matches_uninterrupted
