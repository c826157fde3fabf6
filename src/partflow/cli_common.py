"""What every ``partflow`` command shares: one error prefix, and an argument parser that uses it.

Every error a command reports reaches stderr as one line that starts with :data:`ERROR_PREFIX`:
argument errors from argparse (whose own prefix, ``PROG: error:``, would read ``partflow run
burgers: error:`` under a sub-command) as well as the errors the commands raise.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from typing import NoReturn

from partflow.errors import PartflowError, SimulationBlowUpError
from partflow.thread_settings import OPTIONS as GLOBAL_OPTIONS

ERROR_PREFIX = "partflow: error:"


def print_error(message: str) -> None:
    """Write ``message`` to stderr as one error line under :data:`ERROR_PREFIX`."""
    print(f"{ERROR_PREFIX} {message}", file=sys.stderr)


def exit_status(run: Callable[[], int]) -> int:
    """``run()``'s exit status; a blow-up is one error line and status 3, any other partflow error one
    line and status 2."""
    try:
        return run()
    except SimulationBlowUpError as error:
        print_error(f"blow-up at step {error.step}, t = {error.time:g}: {error}")
        return 3
    except PartflowError as error:
        print_error(str(error))
        return 2


class Parser(argparse.ArgumentParser):
    """:class:`argparse.ArgumentParser` whose argument errors read ``partflow: error: ...`` (the usage
    line of the command stays above it); its sub-parsers are of this class too."""

    def error(self, message: str) -> NoReturn:
        self.print_usage(sys.stderr)
        if message.startswith("unrecognized arguments") and any(
                option in message.split() for option in GLOBAL_OPTIONS):
            message += (f"; {' and '.join(GLOBAL_OPTIONS)} are global options: give them before the command "
                        "(partflow --threads N run ...)")
        self.exit(2, f"{ERROR_PREFIX} {message}\n")
