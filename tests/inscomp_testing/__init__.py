"""Builders of test inputs shared by several test folders (NMEA/UBX logs, ROS bags, CSV files).

Not a test folder: pytest collects nothing here. ``tests/`` is on ``sys.path`` (``pythonpath``
in ``pyproject.toml``), so a test imports ``from inscomp_testing.gnss_logs import nmea_log``.
The command-line runners are fixtures of ``tests/conftest.py`` instead.
"""
