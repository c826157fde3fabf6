"""``python -m partflow``: the ``partflow`` command (:func:`partflow.cli.main`)."""

import sys

from partflow.cli import main

if __name__ == "__main__":
    sys.exit(main())
