"""inscomp batch: many logs on a Dask cluster, outputs equal to the single command's.

Each test that runs logs starts a cluster of its own (a LocalCluster of the command, or a
real ``dask scheduler`` and ``dask worker`` on 127.0.0.1) and tears it down; the logs are
small (60 s at 100 Hz) except in the kill test, which needs logs long enough to be killed
half-way.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from inscomp.io import write_table
from inscomp.sim.thesis import simulate

LEDGER = ".inscomp-batch/ledger.jsonl"
CORRUPT = "time,ax,ay,az\n0,0.1,0.2,0.3\n0.01,0.1,bar,0.3\n"


def _log(path: Path, seed: int, duration_s: float | None = None) -> Path:
    s = simulate("thesis-oscillating", seed=seed)
    cols = {"time": s.time, **{k: s.columns[k] for k in ("ax", "ay", "az")}}
    if duration_s is not None:
        import numpy as np

        n = int(duration_s * 100)
        reps = -(-n // s.time.size)
        cols = {"time": np.arange(n) * 0.01,
                **{k: np.tile(v, reps)[:n] for k, v in cols.items() if k != "time"}}
    write_table(path, cols)
    return path


def _summary(out: Path) -> list[dict]:
    with open(out / "summary.csv", newline="") as f:
        return list(csv.DictReader(f))


def _ledger_names(out: Path) -> list[str]:
    lines = (out / LEDGER).read_text().splitlines()
    return [json.loads(ln)["name"] for ln in lines]


def _no_drafts(out: Path) -> None:
    left = [p for p in out.rglob("*") if p.name.endswith((".part", ".old"))]
    assert not left, left
    assert not list((out / ".inscomp-batch" / "work").iterdir())
    manifest = set(json.loads((out / ".inscomp-manifest.json").read_text())["files"])
    present = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    assert present - {".inscomp-manifest.json"} <= manifest


@pytest.fixture(scope="module")
def fleet(tmp_path_factory, cli):
    """Eight logs, one corrupt log, and what the single command writes for each good one."""
    root = tmp_path_factory.mktemp("fleet")
    (root / "logs").mkdir()
    logs = [_log(root / "logs" / f"agv{i:02d}.csv", seed=i) for i in range(8)]
    bad = root / "logs" / "agv99.csv"
    bad.write_text(CORRUPT)
    refs = root / "refs"
    refs.mkdir()
    for log in logs:
        r = cli("process", log, "--method", "periodic", "--out", refs / log.name, "-q")
        assert r.code == 0, r.err
    return root, logs, bad, refs


@pytest.fixture(scope="module")
def first_run(fleet, cli):
    """The eight logs and the corrupt one on a LocalCluster of 2 workers."""
    root, logs, bad, _refs = fleet
    out = root / "res"
    r = cli("batch", "process", *logs, bad, "--method", "periodic", "--out", out,
                "--workers", "2")
    return out, r


def test_eight_logs_and_a_corrupt_one_on_two_workers(fleet, first_run):
    root, logs, bad, refs = fleet
    out, r = first_run
    assert r.code == 1, r.err
    assert "Traceback" not in r.err
    assert f"inscomp: failed: {bad}: column 'ay': expected a number, got 'bar'" in r.err
    assert "8 ok, 1 failed, 0 skipped" in r.err
    for log in logs:
        assert (out / log.name).read_bytes() == (refs / log.name).read_bytes(), log.name
    rows = _summary(out)
    assert [row["input"] for row in rows] == [str(p) for p in [*logs, bad]]
    assert [row["status"] for row in rows] == ["ok"] * 8 + ["failed"]
    assert all(row["rows"] == "6000" and row["output"] == f"agv0{i}.csv" and not row["error"]
               for i, row in enumerate(rows[:8]))
    assert "expected a number, got 'bar'" in rows[8]["error"] and rows[8]["output"] == ""
    assert all(abs(float(row["duration_s"]) - 59.99) < 1e-9 for row in rows[:8])
    assert len({row["worker"] for row in rows}) == 2             # both workers took logs
    import pyarrow.parquet as pq

    table = pq.read_table(out / "summary.parquet")
    assert table.column("status").to_pylist() == [row["status"] for row in rows]
    assert table.column("rows").to_pylist() == [6000] * 8 + [None]
    # the final position of the summary is the output's last row, bit for bit
    last = (refs / logs[3].name).read_text().strip().splitlines()[-1].split(",")
    assert float(rows[3]["pz_final_m"]) == float(last[-1])
    page = (out / "index.html").read_text()
    assert page.index("agv99.csv") < page.index("href='agv00.csv'")
    _no_drafts(out)


def test_resume_redoes_nothing(fleet, first_run, cli):
    root, logs, bad, _refs = fleet
    out, _ = first_run
    before = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in out.glob("agv*.csv")}
    r = cli("batch", "process", *logs, bad, "--method", "periodic", "--out", out,
            "--workers", "2", "--resume")
    assert r.code == 1, r.err                          # the corrupt log is tried, and fails
    assert "0 ok, 1 failed, 8 skipped" in r.err
    assert {p.name: (p.stat().st_ino, p.stat().st_mtime_ns)
            for p in out.glob("agv*.csv")} == before
    assert [row["status"] for row in _summary(out)] == ["skipped"] * 8 + ["failed"]
    # the ledger, compacted at the start of the resume, gains only the corrupt log's line
    names = _ledger_names(out)
    assert sorted(names) == sorted([p.stem for p in logs] + ["agv99", "agv99"])
    # a changed setting is a new key: every good log is done again
    r = cli("batch", "process", *logs, "--method", "periodic", "--rule", "simpson",
            "--out", out, "--workers", "1", "--resume", "-q")
    assert r.code == 0, r.err
    assert [row["status"] for row in _summary(out)] == ["ok"] * 8
    _no_drafts(out)


@pytest.mark.slow
@pytest.mark.posix
def test_kill_half_way_then_resume_does_each_log_once(tmp_path, cli, cli_process):
    logs = [_log(tmp_path / f"long{i}.csv", seed=i, duration_s=900) for i in range(2)]
    for i in range(2, 8):
        logs.append(tmp_path / f"long{i}.csv")
        shutil.copyfile(logs[i % 2], logs[-1])
    out = tmp_path / "res"
    args = ["batch", "process", *logs, "--method", "none",
            "--out", out]
    proc = cli_process.start(*args, "--workers", "1", "-q", start_new_session=True,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            if (out / LEDGER).is_file() and len(_ledger_names(out)) >= 2:
                break
            assert proc.poll() is None, proc.stderr.read().decode()
            time.sleep(0.01)
        os.killpg(proc.pid, signal.SIGKILL)          # the driver, its scheduler and worker
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait(timeout=30)
    done = _ledger_names(out)
    assert 2 <= len(done) < 8, done
    for p in out.glob("long*.csv"):                   # what is there is whole
        assert p.stem in done
    r = cli("batch", *args[1:], "--workers", "1", "--resume", "-q")
    assert r.code == 0, r.err
    rows = _summary(out)
    assert [row["input"] for row in rows] == [str(p) for p in logs]
    assert [row["status"] for row in rows] == ["skipped" if p.stem in done else "ok"
                                               for p in logs]
    assert sorted(_ledger_names(out)) == sorted(p.stem for p in logs)     # once each
    ref = tmp_path / "ref.csv"
    for log in logs[:2]:
        assert cli("process", log, "--method", "none", "--out", ref, "-q").code == 0
        for copy in logs[logs.index(log)::2]:
            assert (out / copy.name).read_bytes() == ref.read_bytes(), copy.name
    _no_drafts(out)


@pytest.fixture
def dask_cluster(tmp_path):
    """A real ``dask scheduler`` and one ``dask worker`` on 127.0.0.1, torn down after."""
    dask = Path(sys.executable).parent / "dask"
    sched_file = tmp_path / "scheduler.json"
    procs = []
    try:
        procs.append(subprocess.Popen(
            [str(dask), "scheduler", "--host", "127.0.0.1", "--port", "0",
             "--dashboard-address", "127.0.0.1:0", "--scheduler-file", str(sched_file)],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True))
        deadline = time.monotonic() + 60
        while not sched_file.is_file() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        procs.append(subprocess.Popen(
            [str(dask), "worker", address, "--nworkers", "1", "--nthreads", "1",
             "--host", "127.0.0.1", "--no-dashboard"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True))
        yield address
    finally:
        for p in reversed(procs):
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except ProcessLookupError:
                continue
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=20)


@pytest.mark.slow
def test_through_a_running_scheduler(fleet, dask_cluster, tmp_path, cli, monkeypatch):
    root, logs, _bad, refs = fleet
    monkeypatch.chdir(root)                          # relative inputs, read where given
    rel = [os.path.relpath(p, root) for p in logs[:3]]
    out = tmp_path / "res"
    r = cli("batch", "process", *rel, "--method", "periodic", "--out", out,
            "--scheduler", dask_cluster)
    assert r.code == 0, r.err
    assert "3 ok, 0 failed, 0 skipped" in r.err
    for log in logs[:3]:
        assert (out / log.name).read_bytes() == (refs / log.name).read_bytes()
    assert [row["input"] for row in _summary(out)] == rel
    # calibrate through the same cluster: the JSON equals the single command's
    st = root / "st.csv"
    s = simulate("thesis-stationary", seed=1)
    write_table(st, s.columns)
    r = cli("batch", "calibrate", "st.csv", "--out", tmp_path / "cal", "--scheduler",
            dask_cluster, "-q")
    assert r.code == 0, r.err
    assert cli("calibrate", "st.csv", "--out", tmp_path / "cal1.json", "-q").code == 0
    assert (tmp_path / "cal" / "st.json").read_bytes() == (tmp_path / "cal1.json").read_bytes()
    row = _summary(tmp_path / "cal")[0]
    cal = json.loads((tmp_path / "cal1.json").read_text())
    assert float(row["bias_z_m_s2"]) == cal["bias_m_s2"][2]
    assert float(row["dv_x_m_s_per_step"]) == cal["d_v"][0]


def test_unreachable_scheduler_is_one_line_exit_2(tmp_path, cli):
    log = _log(tmp_path / "a.csv", seed=0)
    r = cli("batch", "process", log, "--method", "none", "--out", tmp_path / "res",
            "--scheduler", "tcp://127.0.0.1:9")
    assert r.code == 2
    assert r.err.startswith("inscomp: error: Expected a running Dask scheduler at "
                            "tcp://127.0.0.1:9")
    assert len(r.err.strip().splitlines()) == 1


@pytest.mark.parametrize("extra, match", [
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "got both"),
    (["--format", "xlsx"], "Expected --format csv or parquet"),
    (["--calibration-pattern", "{stem}.json", "--calibration", "{log}"],
     "one for all logs"),
    (["--bogus"], "No such option: --bogus"),
])
def test_bad_usage_exit_2_before_any_cluster(tmp_path, cli, extra, match):
    log = _log(tmp_path / "a.csv", seed=0)
    args = [str(log) if a == "{log}" else a for a in extra]
    r = cli("batch", "process", log, "--method", "none", "--out", tmp_path / "res", *args)
    assert r.code == 2, r.err
    assert match in r.err
    assert "Traceback" not in r.err
    assert not (tmp_path / "res").exists()


def test_usage_errors_of_commands_and_folders(tmp_path, cli):
    log = _log(tmp_path / "a.csv", seed=0)
    r = cli("batch", "spectrum", log, "--out", tmp_path / "r")
    assert r.code == 2 and "Expected a command that reads a log and writes --out" in r.err
    assert "calibrate" in r.err and "navigate" in r.err and "process" in r.err
    r = cli("batch", "calibrate", log, "--out", tmp_path / "r", "--format", "parquet")
    assert r.code == 2 and "which writes JSON" in r.err
    r = cli("batch", "navigate", log, "--out", tmp_path / "r")
    assert r.code == 2 and "Expected --gnss FILE or --gnss-pattern PATTERN" in r.err
    r = cli("batch", "process", tmp_path / "*.none", "--method", "none", "--out", tmp_path / "r")
    assert r.code == 2 and "matches no file" in r.err
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "keep.txt").write_text("mine")
    r = cli("batch", "process", log, "--method", "none", "--out", mine)
    assert r.code == 2 and "that inscomp did not make" in r.err
    r = cli("batch", "process", log, "--method", "none", "--out", tmp_path)
    assert r.code == 2 and "contains the input" in r.err
    assert (mine / "keep.txt").read_text() == "mine"
    assert not (tmp_path / "r").exists()


def test_help_lists_the_batchable_commands(cli):
    r = cli("batch", "--help")
    assert r.code == 0
    listed = r.out.split("Commands: ", 1)[1].split(".", 1)[0].split(", ")
    assert {"calibrate", "process", "navigate", "convert", "motion", "waves"} <= set(listed)
    assert not {"spectrum", "stream", "demo", "simulate", "inspect", "batch"} & set(listed)
    r = cli("batch", "navigate", "--help")
    assert r.code == 0
    assert "--gnss-pattern" in r.out and "--smooth" in r.out and "--scheduler" in r.out


def _nav_run(folder: Path, seed: int) -> Path:
    """60 s of a level IMU at rest (100 Hz, FRD: f_b = [0, 0, -g]) and GNSS at 1 Hz."""
    import numpy as np

    folder.mkdir()
    rng = np.random.default_rng(seed)
    n = 6000
    noise = {k: rng.normal(0.0, 0.01 if k[0] == "a" else 1e-3, n)
             for k in ("ax", "ay", "az", "gx", "gy", "gz")}
    noise["az"] = noise["az"] - 9.80665
    write_table(folder / "imu.csv", {"time": np.arange(n) * 0.01, **noise})
    tg = np.arange(60.0)
    write_table(folder / "gnss.csv", {"time": tg, "lat_deg": np.full(60, 35.1),
                                      "lon_deg": np.full(60, 129.0),
                                      "height_m": np.full(60, 10.0)})
    return folder


@pytest.mark.slow
def test_navigate_finds_gnss_beside_each_imu_log(tmp_path, cli):
    runs = [_nav_run(tmp_path / "run1", 1), _nav_run(tmp_path / "run2", 2)]
    (tmp_path / "run3").mkdir()
    shutil.copyfile(runs[0] / "imu.csv", tmp_path / "run3" / "imu.csv")     # no GNSS beside
    out = tmp_path / "nav"
    opts = ["--heading-deg", "0", "--outage", "20:35", "--smooth"]
    r = cli("batch", "navigate", str(tmp_path / "run*" / "imu.csv"), "--gnss-pattern",
            "gnss.csv", *opts, "--out", out, "--workers", "2", "-q")
    assert r.code == 1, r.err
    rows = _summary(out)
    assert [row["status"] for row in rows] == ["ok", "ok", "failed"]
    assert "expected one file for --gnss" in rows[2]["error"]
    assert [row["output"] for row in rows[:2]] == ["run1__imu.csv", "run2__imu.csv"]
    ref = tmp_path / "ref.csv"
    for run, row in zip(runs, rows, strict=False):
        assert cli("navigate", "--imu", run / "imu.csv", "--gnss", run / "gnss.csv", *opts,
                   "--out", ref, "-q").code == 0
        assert (out / row["output"]).read_bytes() == ref.read_bytes()
        assert row["rows"] == "5999"
        assert 0 < float(row["filter_rms_m"]) <= float(row["filter_max_m"])
        assert 0 < float(row["smoother_rms_m"]) <= float(row["smoother_max_m"])
        assert float(row["sd_h_final_m"]) > 0


def test_a_stop_while_a_log_is_put_in_place_keeps_it_in_the_summary(fleet, tmp_path, cli,
                                                                    monkeypatch):
    """Ctrl-C (or SIGTERM) landing while the folder puts a finished log's outputs in place:
    the stop waits for that step, so the log is in the summary with its output (it was in
    place and in the ledger, but missing from the summary, which was not written at all
    when it was the first)."""
    from inscomp.batch.folder import BatchFolder

    _root, logs, _bad, _refs = fleet
    moved = []
    real_move = BatchFolder._move

    def move_then_stop(self, src, dst):
        real_move(self, src, dst)
        moved.append(dst)
        if len(moved) == 1:
            os.kill(os.getpid(), signal.SIGINT)      # held until the log is counted

    monkeypatch.setattr(BatchFolder, "_move", move_then_stop)
    out = tmp_path / "res"
    r = cli("batch", "process", *logs[:3], "--method", "periodic", "--out", out,
            "--workers", "1", "-q")
    assert r.code == 130, r.err
    assert moved, "no log was put in place"
    rows = _summary(out)
    ok = {row["output"] for row in rows if row["status"] == "ok"}
    present = {p.name for p in out.glob("*.csv") if p.name != "summary.csv"}
    assert ok and ok == present and moved[0].name in ok
    _no_drafts(out)
