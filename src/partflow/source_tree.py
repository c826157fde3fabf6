"""The harness and its reference tables under the ``partflow`` namespace, in a wheel and in a checkout.

A checkout keeps the harness and its tables in the top-level folders ``verification/`` and
``reference_data/`` (the design card's layout). The wheel ships them as the sub-packages
``partflow.verification`` and ``partflow.reference_data`` (``package-dir`` in ``pyproject.toml``),
so that nothing generic lands in site-packages. Run from a checkout (``PYTHONPATH=src:.``, or an
editable install), :func:`install` maps those two names onto the folders of the checkout that holds
the package's own sources, ahead of any other finder: an editable install of another tree never
lends its harness to this tree's package. In a wheel there is no checkout and nothing is mapped.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from importlib.abc import MetaPathFinder
from importlib.machinery import ModuleSpec
from importlib.util import spec_from_file_location
from pathlib import Path
from types import ModuleType

#: partflow's own folder (``<root>/src/partflow`` in a checkout).
PACKAGE = Path(__file__).resolve().parent
#: Sub-package of partflow -> its folder in a checkout (as ``[tool.setuptools] package-dir`` maps them).
FOLDERS = {"partflow.verification": "verification", "partflow.reference_data": "reference_data"}


def checkout_root(package: Path) -> Path | None:
    """The checkout that holds ``package`` as ``<root>/src/partflow`` beside the folders of
    :data:`FOLDERS`; None for an installed wheel (the folders are sub-packages there)."""
    root = package.parent.parent
    if package.parent.name != "src" or not (root / "pyproject.toml").is_file():
        return None
    return root if all((root / folder / "__init__.py").is_file() for folder in FOLDERS.values()) else None


class CheckoutFinder(MetaPathFinder):
    """Finds the packages of :data:`FOLDERS` in the checkout ``root``; their sub-modules are then found
    through the package's ``__path__`` as usual."""

    def __init__(self, root: Path) -> None:
        self.root = root

    def find_spec(self, fullname: str, path: Sequence[str] | None = None,
                  target: ModuleType | None = None) -> ModuleSpec | None:
        folder = FOLDERS.get(fullname)
        if folder is None:
            return None
        location = self.root / folder
        return spec_from_file_location(fullname, location / "__init__.py", submodule_search_locations=[str(location)])


def install(package: Path = PACKAGE) -> None:
    """Put a :class:`CheckoutFinder` first on ``sys.meta_path`` when ``package`` (partflow's folder)
    lies in a checkout; once per process."""
    root = checkout_root(package)
    if root is not None and not any(isinstance(finder, CheckoutFinder) for finder in sys.meta_path):
        sys.meta_path.insert(0, CheckoutFinder(root))
