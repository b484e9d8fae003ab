"""Reports: offline HTML pages with figures, tables and the run's settings, in one folder.

:class:`Report` (:mod:`~inscomp.report.html`) assembles a page; the pages of the commands are
:func:`process_report` (:mod:`~inscomp.report.thesis`), :func:`navigation_report`
(:mod:`~inscomp.report.nav`), :func:`allan_report` (:mod:`~inscomp.report.allan`) and the
demo's :func:`run_demo` (:mod:`~inscomp.report.demo`). Those are imported on first use, so
that the command line can import :mod:`inscomp.report.html` at start-up cheaply.
"""

import importlib

from inscomp.report.html import Report, figure, set_command_line

_LAZY = {"process_report": "thesis", "navigation_report": "nav", "allan_report": "allan",
         "run_demo": "demo"}

__all__ = ["Report", "figure", "set_command_line", *_LAZY]


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module(f"inscomp.report.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'inscomp.report' has no attribute {name!r}")
