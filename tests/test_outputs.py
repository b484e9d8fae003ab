"""``outputs``: a file appears whole or not at all, several outputs appear together, and an
error names the file the user asked for, never its temporary draft."""

import os
import stat

import pytest

from inscomp.errors import InputError
from inscomp.outputs import all_or_nothing, atomic_path


def _listing(folder):
    return sorted(p.name for p in folder.iterdir())


def test_a_file_appears_only_when_written_whole(tmp_path):
    target = tmp_path / "out.csv"
    target.write_text("old\n")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            assert tmp.parent == tmp_path and tmp != target
            tmp.write_text("half")
            raise RuntimeError("disk full")
    assert target.read_text() == "old\n" and _listing(tmp_path) == ["out.csv"]   # no draft
    with atomic_path(target) as tmp:
        tmp.write_text("new\n")
        assert target.read_text() == "old\n"             # not before the block ends
    assert target.read_text() == "new\n" and _listing(tmp_path) == ["out.csv"]


def test_an_error_names_the_file_not_its_draft(tmp_path):
    target = tmp_path / "out.csv"
    with pytest.raises(InputError) as e:
        with atomic_path(target) as tmp:
            raise InputError(f"{tmp}: expected column names without commas")
    assert str(e.value) == f"{target}: expected column names without commas"
    with pytest.raises(InputError, match=r"nowhere.*does not exist"):
        with atomic_path(tmp_path / "nowhere" / "out.csv"):
            pass
    assert _listing(tmp_path) == []


def test_outputs_of_one_run_appear_together_or_not_at_all(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.json"
    with pytest.raises(OSError):
        with all_or_nothing():
            with atomic_path(a) as tmp:
                tmp.write_text("a\n")
            assert not a.exists()                        # held back until the block ends
            raise OSError(28, "No space left on device")  # e.g. while writing the report
    assert _listing(tmp_path) == []
    with all_or_nothing():
        for path in (a, b):
            with atomic_path(path) as tmp:
                tmp.write_text(path.name)
        assert _listing(tmp_path) != ["a.csv", "b.json"]
    assert _listing(tmp_path) == ["a.csv", "b.json"] and b.read_text() == "b.json"


@pytest.mark.posix
def test_a_file_gets_the_mode_of_any_new_file(tmp_path):
    mask = os.umask(0o022)
    try:
        with atomic_path(tmp_path / "out.csv") as tmp:
            tmp.write_text("x\n")
        (tmp_path / "plain.csv").write_text("x\n")
    finally:
        os.umask(mask)
    modes = [stat.S_IMODE((tmp_path / n).stat().st_mode) for n in ("plain.csv", "out.csv")]
    assert modes == [0o644, 0o644]


def test_a_report_never_replaces_a_simulated_data_set(tmp_path):
    """A folder of one kind is never replaced by one of another: a report written to the
    folder of a simulated data set (the input of later runs) is refused and the data set
    kept, also for data sets whose manifest predates kinds; a report still replaces a
    report, and a data set a data set."""
    import json

    from inscomp.outputs import MANIFEST, check_outputs, output_folder

    data = tmp_path / "agv"
    with output_folder(data, command="inscomp simulate agv-terminal", kind="data set") as tmp:
        (tmp / "imu.csv").write_text("time,ax\n0,1\n")
    assert json.loads((data / MANIFEST).read_text())["kind"] == "data set"
    for attempt in (lambda: check_outputs(folders=[data]),
                    lambda: output_folder(data, command="inscomp process x").__enter__()):
        with pytest.raises(InputError, match="is a data set inscomp made by 'inscomp simulate "
                                             "agv-terminal', not a report"):
            attempt()
    assert (data / "imu.csv").read_text() == "time,ax\n0,1\n"
    # a manifest written before kinds were: its command says it is a data set
    old = json.loads((data / MANIFEST).read_text())
    del old["kind"]
    (data / MANIFEST).write_text(json.dumps(old))
    with pytest.raises(InputError, match="not a report"):
        check_outputs(folders=[data])
    with pytest.raises(InputError, match="is a data set .* not a batch"):
        check_outputs(folders=[data], kind="batch")
    with output_folder(data, command="inscomp simulate agv-terminal", kind="data set") as tmp:
        (tmp / "imu.csv").write_text("time,ax\n0,2\n")
    assert (data / "imu.csv").read_text() == "time,ax\n0,2\n"
    report = tmp_path / "report"
    for n in (1, 2):
        with output_folder(report, command="inscomp process x") as tmp:
            (tmp / "index.html").write_text(str(n))
    assert (report / "index.html").read_text() == "2"
    with pytest.raises(InputError, match="is a report inscomp made .* not a data set"):
        check_outputs(folders=[report], kind="data set")


def test_the_boundary_removes_the_drafts_a_stop_left(tmp_path):
    """A draft whose cleanup never got in place (a stop between its creation and the with
    block that owns it: simulated by entering and never leaving) is removed when
    ``tracking_drafts`` ends; what was put in place stays, together or alone."""
    from inscomp.outputs import output_folder, tracking_drafts

    with tracking_drafts() as live:
        held = [atomic_path(tmp_path / "a.csv"), output_folder(tmp_path / "rep")]
        orphan, orphan_dir = (cm.__enter__() for cm in held)              # never left
        (orphan_dir / "index.html").write_text("x")
        with atomic_path(tmp_path / "b.csv") as tmp:
            tmp.write_text("b")
        with all_or_nothing():
            with atomic_path(tmp_path / "c.csv") as tmp:
                tmp.write_text("c")
            with output_folder(tmp_path / "rep2") as folder:
                (folder / "index.html").write_text("r")
        assert orphan.exists() and orphan_dir.is_dir()
        assert live == {orphan, orphan_dir}               # the put-in-place ones forgotten
    assert not orphan.exists() and not orphan_dir.exists()
    del held
    assert (tmp_path / "b.csv").read_text() == "b" and (tmp_path / "c.csv").read_text() == "c"
    assert (tmp_path / "rep2" / "index.html").read_text() == "r"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.csv", "c.csv", "rep2"]


def _replace_report(tmp_path, at: int, action, expected):
    """Write report ``rep`` ("old"), then replace it ("new") with the ``at``-th rename of
    the swap calling ``action()`` first, inside ``tracking_drafts``, expecting the exception
    ``expected``; returns the renames' targets."""
    import os
    import unittest.mock as mock

    from inscomp.outputs import output_folder, tracking_drafts

    with output_folder(tmp_path / "rep") as f:
        (f / "index.html").write_text("old")
    real_replace = os.replace
    calls = []

    def replace(a, b):
        calls.append(b)
        if len(calls) == at:
            action()
        real_replace(a, b)

    with pytest.raises(expected), tracking_drafts(), \
            mock.patch("inscomp.outputs.os.replace", replace), \
            output_folder(tmp_path / "rep") as f:
        (f / "index.html").write_text("new")
    return calls


def test_a_stop_while_a_report_folder_is_replaced_leaves_one_of_them(tmp_path):
    """A signal that comes while a report folder replaces the one before is held until
    both renames are done (before, between them the folder did not exist and, on a stop,
    stayed missing, the old one hidden in a draft); the folder it replaced goes at the
    boundary whatever comes after."""
    import os
    import signal

    calls = _replace_report(tmp_path, 1, lambda: os.kill(os.getpid(), signal.SIGINT),
                            KeyboardInterrupt)
    assert len(calls) == 2
    assert (tmp_path / "rep" / "index.html").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


def test_a_failed_swap_of_report_folders_keeps_the_one_before(tmp_path):
    """Where the new folder cannot be renamed into place once the old one has been moved
    aside (a writer that made the folder meanwhile, a locked file), the old one is put back,
    and the error is raised: neither folder was lost before, nor is now."""
    def locked():
        raise PermissionError(13, "locked")

    _replace_report(tmp_path, 2, locked, PermissionError)
    assert (tmp_path / "rep" / "index.html").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]
