"""The test folders mirror the package without shadowing anything: this folder is named ``io``
like the standard library's module, which every test still gets (``--import-mode=importlib``,
no ``__init__.py`` in the test folders)."""

import importlib
import io
import sys


def test_io_is_the_standard_library():
    assert io.open is open                       # builtins.open is the standard io.open
    assert io.StringIO.__module__ in ("io", "_io")
    assert importlib.import_module("io") is sys.modules["io"] is io
    assert not hasattr(io, "test_import_mode")   # this folder is no package named io


def test_this_file_is_imported_under_a_name_of_its_own():
    assert __name__ != "io" and not __name__.startswith("io.")
    assert __name__.endswith("test_import_mode")
