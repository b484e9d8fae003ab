"""inscomp.batch.folder: an inscomp folder, written as logs finish, safe to kill and resume."""

from __future__ import annotations

import json

import pytest

from inscomp.batch import BatchFolder
from inscomp.batch.folder import INFO, LEDGER, WORK
from inscomp.errors import ConfigError, InputError
from inscomp.outputs import MANIFEST


def _open(path, resume=False, inputs=(), command="process"):
    return BatchFolder.open(path, info={"command": command}, command_line="inscomp batch",
                            inputs=inputs, resume=resume)


def _finish(folder, name, text="out\n", key="k1"):
    """What a worker leaves: a work folder with the output and a report folder."""
    work = folder.work / f"{name}.w"
    (work / "report").mkdir(parents=True)
    (work / f"{name}.csv").write_text(text)
    (work / "report" / "index.html").write_text("<p>report</p>")
    return {"index": 0, "name": name, "input": f"{name}.csv", "status": "ok", "key": key,
            "work": work.name, "outputs": [(f"{name}.csv", f"{name}.csv"),
                                           ("report", f"reports/{name}")]}


def _manifest(path):
    return set(json.loads((path / MANIFEST).read_text())["files"])


def test_new_folder_is_inscomps_and_results_move_in(tmp_path):
    out = tmp_path / "res"
    folder = _open(out)
    folder.commit([_finish(folder, "a")])
    folder.close()
    assert (out / "a.csv").read_text() == "out\n"
    assert (out / "reports" / "a" / "index.html").is_file()
    assert not list((out / WORK).iterdir())
    assert {"a.csv", "reports/a/index.html", INFO, LEDGER} <= _manifest(out)
    rec = json.loads((out / LEDGER).read_text().splitlines()[-1])
    assert rec["status"] == "ok" and rec["sizes"]["a.csv"] == 4


def test_user_folder_file_and_input_inside_are_refused(tmp_path):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="did not make"):
        _open(tmp_path / "mine")
    (tmp_path / "f").write_text("x")
    with pytest.raises(InputError, match="not a folder inscomp made"):
        _open(tmp_path / "f")
    out = tmp_path / "res"
    _open(out).close()
    (out / "log.csv").write_text("time\n")
    with pytest.raises(InputError, match="contains the input"):
        _open(out, inputs=[out / "log.csv"])
    with pytest.raises(InputError, match="holds files inscomp did not write"):
        _open(out, resume=True)
    assert (tmp_path / "mine" / "notes.txt").read_text() == "mine"


def test_second_batch_on_a_folder_in_use_is_refused(tmp_path):
    first = _open(tmp_path / "res")
    with pytest.raises(InputError, match="in use by another inscomp batch"):
        _open(tmp_path / "res", resume=True)
    first.close()
    _open(tmp_path / "res", resume=True).close()


def test_resume_keeps_records_and_checks_completeness(tmp_path):
    out = tmp_path / "res"
    folder = _open(out)
    folder.commit([_finish(folder, "a"), {**_finish(folder, "b"), "key": "k2"}])
    folder.close()
    with open(out / LEDGER, "a") as f:
        f.write('{"name": "c", "status": "o')          # torn by a kill
    (out / "b.csv").write_text("cut")                   # no longer what was written
    folder = _open(out, resume=True)
    assert set(folder.records) == {"a", "b"}
    assert folder.complete_key("a") == "k1"
    assert folder.complete_key("b") is None
    assert folder.complete_key("c") is None
    folder.close()
    assert len((out / LEDGER).read_text().splitlines()) == 2


def test_resume_of_another_command_is_refused(tmp_path):
    _open(tmp_path / "res").close()
    with pytest.raises(ConfigError, match="holds a batch of 'process'"):
        _open(tmp_path / "res", resume=True, command="calibrate")


def test_leftovers_of_a_kill_are_cleaned_and_nothing_else(tmp_path):
    out = tmp_path / "res"
    folder = _open(out)
    folder.commit([_finish(folder, "a")])
    folder.close()
    (out / WORK / "b.123").mkdir()
    (out / WORK / "b.123" / "b.csv").write_text("half")
    (out / ".summary.csv.abcd_123.part").write_text("half")
    _open(out, resume=True).close()
    assert not list((out / WORK).iterdir())
    assert not (out / ".summary.csv.abcd_123.part").exists()
    assert (out / "a.csv").read_text() == "out\n"


def test_without_resume_an_earlier_batch_is_replaced(tmp_path):
    out = tmp_path / "res"
    folder = _open(out)
    folder.commit([_finish(folder, "a")])
    folder.close()
    folder = _open(out)
    assert folder.records == {}
    folder.close()
    assert not (out / "a.csv").exists()


def test_redo_replaces_the_report_and_a_failure_removes_old_outputs(tmp_path):
    out = tmp_path / "res"
    folder = _open(out)
    folder.commit([_finish(folder, "a")])
    folder.commit([_finish(folder, "a", text="new\n", key="k9")])
    assert (out / "a.csv").read_text() == "new\n"
    assert (out / "reports" / "a" / "index.html").is_file()
    folder.commit([{"index": 0, "name": "a", "input": "a.csv", "status": "failed",
                    "error": "bad", "work": None}])
    folder.close()
    assert not (out / "a.csv").exists() and not (out / "reports" / "a").exists()
    assert not {f for f in _manifest(out) if f.startswith(("a.csv", "reports/a"))}
