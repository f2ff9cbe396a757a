"""Smoke campaigns on Dask: a LocalCluster, worker-count independence, an external
scheduler, resume.  The smoke preset has a fixed latency, so every run of the same
episodes must give the same episodes.jsonl lines (up to order)."""
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from potgame_campaign.cli import main

SMOKE = Path(__file__).resolve().parents[2] / "config" / "campaigns" / "smoke.yaml"
BIN = Path(sys.executable).parent


def _lines(out: Path):
    return sorted((out / "episodes.jsonl").read_text().splitlines())


def _campaign(out: Path, *args) -> int:
    return main([str(SMOKE), "--out", str(out), *args])


@pytest.fixture(scope="module")
def two_workers(tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign") / "two"
    code = _campaign(out, "--workers", "2")
    return code, out


def test_smoke_campaign_on_two_local_workers(two_workers):
    code, out = two_workers
    records = [json.loads(x) for x in _lines(out)]
    assert sorted(r["index"] for r in records) == [0, 1, 2]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["episodes"] == 3
    collided = sum(r["collision"] for r in records)
    assert summary["overall"]["collision"]["count"] == collided
    unsafe = any(r["collision"] or r["crashed"] or r["rod_broke"] for r in records)
    assert code == (1 if unsafe else 0)
    for r in records:
        assert r["cycles"] > 0 and r["latency"] == "fixed:0.02"
        assert set(r["clearance"]) == {p["name"] for p in r["params"]["people"]}
        assert (out / "tracks" / f"episode_{r['index']:05d}.npz").exists()
    for name in ("clearance_hist.png", "outcomes_per_family.png", "solve_time_cdf.png"):
        assert (out / name).stat().st_size > 1000
    assert len(list((out / "gallery").glob("*.png"))) == 2


def test_one_worker_gives_the_same_episodes(two_workers, tmp_path):
    _, out2 = two_workers
    out1 = tmp_path / "one"
    _campaign(out1, "--workers", "1")
    assert _lines(out1) == _lines(out2)


def test_resume_runs_only_the_missing_episodes(two_workers, tmp_path):
    _, full = two_workers
    out = tmp_path / "resumed"
    _campaign(out, "--workers", "1", "--episodes", "2")
    assert len(_lines(out)) == 2
    first = (out / "episodes.jsonl").read_text()
    _campaign(out, "--workers", "1", "--resume")
    text = (out / "episodes.jsonl").read_text()
    assert text.startswith(first) and len(text.splitlines()) == 3
    assert _lines(out) == _lines(full)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start(args):
    return subprocess.Popen([str(BIN / "dask"), *args], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)


def _stop(proc):
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=5)


def test_campaign_on_an_external_scheduler_and_two_workers(two_workers, tmp_path):
    from distributed import Client
    _, full = two_workers
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    procs = [_start(["scheduler", "--host", "127.0.0.1", "--port", str(port),
                     "--no-dashboard"])]
    try:
        deadline = time.monotonic() + 60
        while True:                      # the scheduler is up when a client connects
            try:
                probe = Client(address, timeout="2s", set_as_default=False)
                break
            except OSError:
                assert time.monotonic() < deadline, "dask scheduler did not start"
                time.sleep(0.5)
        for _ in range(2):
            procs.append(_start(["worker", address, "--nthreads", "1", "--host", "127.0.0.1",
                                 "--no-dashboard"]))
        probe.wait_for_workers(2, timeout=90)
        workers = probe.scheduler_info()["workers"]
        probe.close()
        assert len(workers) == 2 and all(w.startswith("tcp://127.0.0.1:") for w in workers)
        out = tmp_path / "external"
        _campaign(out, "--scheduler", address, "--episodes", "2")
        assert _lines(out) == sorted(_lines(full)[k] for k in range(3)
                                     if json.loads(_lines(full)[k])["index"] < 2)
    finally:
        for p in reversed(procs):
            _stop(p)


def test_replay_reproduces_a_fixed_latency_episode(two_workers, tmp_path, capsys):
    _, out = two_workers
    stored = {json.loads(x)["index"]: json.loads(x) for x in _lines(out)}[1]
    png = tmp_path / "ep1.png"
    capsys.readouterr()
    code = main(["replay", str(out / "episodes.jsonl"), "--episode", "1", "--plot", str(png)])
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert code == (1 if stored["collision"] or stored["crashed"] else 0)
    assert report["same_outcome"] and report["replayed"] == report["stored"]
    assert png.stat().st_size > 1000
