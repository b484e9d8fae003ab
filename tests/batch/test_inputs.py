"""inscomp.batch.inputs: files, globs and @LIST files; one output name per log; files beside."""

from __future__ import annotations

import os

import pytest

from inscomp.batch import expand_inputs, find_beside, output_names
from inscomp.errors import ConfigError, InputError


def _touch(path):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("time,ax\n0,1\n")
    return path


def test_files_globs_and_lists_in_order_each_file_once(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for name in ("a.csv", "b.csv", "c.csv", "sub/d.csv"):
        _touch(tmp_path / name)
    (tmp_path / "lists").mkdir()
    (tmp_path / "lists" / "fleet.txt").write_text("# the fleet\n\n../c.csv\n../sub/*.csv\n")
    got = expand_inputs(["b.csv", "*.csv", "@lists/fleet.txt", "./b.csv"])
    assert got == ["b.csv", "a.csv", "c.csv", os.path.join("sub", "d.csv")]


def test_recursive_glob(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _touch(tmp_path / "x/y/z.csv")
    assert expand_inputs(["**/*.csv"]) == [os.path.join("x", "y", "z.csv")]


def test_missing_file_is_kept_to_fail_alone(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert expand_inputs(["nope.csv"]) == ["nope.csv"]


@pytest.mark.parametrize("items, match", [
    (["*.nothing"], "matches no file"),
    (["@absent.txt"], "no such list file"),
    (["@"], "Expected @LIST"),
    (["."], "is a folder"),
    ([], "at least one input"),
])
def test_bad_inputs_are_usage_errors(tmp_path, monkeypatch, items, match):
    monkeypatch.chdir(tmp_path)
    with pytest.raises((ConfigError, InputError), match=match):
        expand_inputs(items)


def test_names_are_stems_and_folders_tell_clashes_apart(tmp_path):
    paths = [str(tmp_path / "agv01" / "day.csv"), str(tmp_path / "agv02" / "day.csv.gz"),
             str(tmp_path / "agv02" / "night.parquet"), str(tmp_path / "x" / "summary.csv"),
             str(tmp_path / "x" / ".hidden.csv")]
    assert output_names(paths) == ["agv01__day", "agv02__day", "night", "x__summary",
                                   "x__.hidden"]


def test_names_case_insensitive_clash(tmp_path):
    assert output_names([str(tmp_path / "a" / "Log.csv"), str(tmp_path / "b" / "log.csv")]) \
        == ["a__Log", "b__log"]


def test_beside_by_stem_glob_and_parent(tmp_path):
    log = _touch(tmp_path / "run1" / "imu_1730.csv")
    gnss = _touch(tmp_path / "run1" / "imu_1730.pos")
    other = _touch(tmp_path / "gnss" / "run1.nmea")
    assert find_beside(str(log), "{stem}.pos", "--gnss") == str(gnss)
    assert find_beside(str(log), "*.pos", "--gnss") == str(gnss)
    assert os.path.samefile(find_beside(str(log), "../gnss/{parent}.nmea", "--gnss"), other)


def test_beside_none_or_several_fail_that_log(tmp_path):
    log = _touch(tmp_path / "imu.csv")
    with pytest.raises(InputError, match="expected one file for --gnss .* found no file"):
        find_beside(str(log), "gnss.csv", "--gnss")
    _touch(tmp_path / "g1.csv")
    _touch(tmp_path / "g2.csv")
    with pytest.raises(InputError, match="found 2 files"):
        find_beside(str(log), "g*.csv", "--gnss")
    with pytest.raises(ConfigError, match="fields"):
        find_beside(str(log), "{date}.csv", "--gnss")
