"""Sphinx configuration of partflow's documentation site (``nox -s docs``).

Two pieces of each page are generated from the code at build time, so they cannot fall behind it:
``.. partflow-modules:: PACKAGE`` lines become an ``automodule`` of every module of that package
(numba ``impl/`` modules left out: their kernels are documented by the modules that call them), and the
``.. partflow-studies::`` line becomes the list of verification studies with their reports. The reports
themselves (``reports/``) are copied beside the pages.
"""

from __future__ import annotations

import pkgutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path[:0] = [str(ROOT / "src"), str(ROOT)]

import partflow  # noqa: E402

project = "partflow"
author = "partflow developers"
copyright = "2026, partflow developers"  # noqa: A001 - Sphinx's name
release = version = partflow.__version__
extensions = ["sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.viewcode"]
exclude_patterns = ["_build", "_extra"]
html_extra_path = ["_extra"]
html_theme = "alabaster"
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "show-inheritance": True}
napoleon_numpy_docstring = False
smartquotes = False  # "--full" stays two hyphens


def package_modules(package: str) -> list[str]:
    """``package`` and its modules below it (depth-first, sorted), without ``impl`` packages."""
    module = __import__(package, fromlist=["__path__"])
    names = [package]
    if hasattr(module, "__path__"):
        for info in sorted(pkgutil.iter_modules(module.__path__), key=lambda info: info.name):
            if info.name in ("impl", "__main__"):
                continue
            child = f"{package}.{info.name}"
            names += package_modules(child) if info.ispkg else [child]
    return names


def _is_package(name: str) -> bool:
    return hasattr(__import__(name, fromlist=["__path__"]), "__path__")


def _modules_block(package: str, top_level_only: bool) -> str:
    """An ``automodule`` per module; a package shows its docstring only (the names it re-exports are
    documented where they are defined)."""
    names = package_modules(package)
    if top_level_only:  # the package itself and its plain modules; sub-packages have their own pages
        names = [name for name in names if name == package or (name.count(".") == 1 and not _is_package(name))]
    blocks = [f"``{name}``\n{'-' * (len(name) + 4)}\n\n.. automodule:: {name}\n"
              + ("   :no-members:\n" if _is_package(name) else "") for name in names]
    return "\n".join(blocks)


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def equations_as_literal_blocks(app, what, name, obj, options, lines: list[str]) -> None:
    """Show the indented equations of the docstrings (``tau_w / nu = du/dn |_wall = ...``) as they are
    written: an indented block after a blank line that follows a plain paragraph (not a list, a field,
    a directive or a paragraph already ending in ``::``) becomes a literal block."""
    paragraph: list[str] = []
    index = 0
    while index < len(lines):
        line = lines[index]
        if not line.strip():
            following = next((later for later in lines[index + 1:] if later.strip()), "")
            first = paragraph[0].lstrip() if paragraph else ""
            plain = paragraph and not paragraph[-1].rstrip().endswith("::") and not first.startswith(
                (".. ", "- ", "* ", ":", ">>>")) and not first[:1].isdigit()
            if plain and following and _indent(following) > _indent(paragraph[0]):
                lines[index:index] = ["", "::"]
                index += 2
            paragraph = []
        else:
            paragraph.append(line)
        index += 1


def _studies_block() -> str:
    from partflow.verification import runner

    runner.load_studies()
    lines = []
    for report, title in runner.REPORT_TITLES.items():
        full = (ROOT / "reports" / "full" / f"{report}.md").is_file()
        lines += [f"{title}", "-" * len(title), "", f"Report: `reports/{report}.md <reports/{report}.md>`_"
                  + (f" (full size: `reports/full/{report}.md <reports/full/{report}.md>`_)" if full else ""), ""]
        for name, (where, function) in sorted(runner.STUDIES.items()):
            if where == report:
                summary = (function.__doc__ or "").strip().splitlines()[0] if function.__doc__ else ""
                lines.append(f"- ``{name}``: {summary}")
        lines.append("")
    return "\n".join(lines)


def _expand(app, docname: str, source: list[str]) -> None:
    lines = []
    for line in source[0].splitlines():
        if line.startswith(".. partflow-modules::"):
            argument = line.split("::", 1)[1].split()
            lines.append(_modules_block(argument[0], top_level_only="top-level" in argument[1:]))
        elif line.startswith(".. partflow-studies::"):
            lines.append(_studies_block())
        else:
            lines.append(line)
    source[0] = "\n".join(lines) + "\n"


def setup(app) -> dict[str, bool]:
    app.connect("source-read", _expand)
    app.connect("autodoc-process-docstring", equations_as_literal_blocks, priority=600)  # after napoleon
    return {"parallel_read_safe": True}
