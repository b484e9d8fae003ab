"""The ``inscomp`` command line: a thin layer over the library (see :mod:`inscomp.cli.app`)."""

from inscomp.cli.app import app, main

__all__ = ["app", "main"]
