"""The conduction study's semi-discrete solution repeats bit for bit (issue: scipy's expm_multiply
draws random sign vectors from NumPy's global generator for its norm estimates)."""

import numpy as np

from partflow.verification.studies.conduction import _semi_discrete


def test_semi_discrete_solution_repeats_and_leaves_the_global_generator_alone():
    np.random.seed(1)  # noqa: NPY002 (the legacy global generator is what is tested)
    expected_next = np.random.random()  # noqa: NPY002
    np.random.seed(1)  # noqa: NPY002 (the legacy global generator is what is tested)
    first = _semi_discrete.__wrapped__(64, 0.3, "ps", 1)[2]
    assert np.random.random() == expected_next  # noqa: NPY002 (the caller's global state is restored)
    np.random.seed(2)  # noqa: NPY002 (another global state: the result must not depend on it)
    second = _semi_discrete.__wrapped__(64, 0.3, "ps", 1)[2]
    assert np.array_equal(first, second)
