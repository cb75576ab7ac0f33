"""quadseek on a real Ray cluster on this machine: a head and a second node started with
`ray start` on 127.0.0.1 (one CPU each), a small sweep and a small fan-out run across both,
and a node killed in the middle of the fan-out, whose task is retried on the other."""

from __future__ import annotations

import csv
import json
import os
import secrets
import signal
import socket
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from conftest import HELD_OUT, LEVELS

pytest.importorskip("ray", reason="the Ray tests need ray[tune]")

RAY = [sys.executable, "-c", "import sys; from ray.scripts.scripts import main; sys.exit(main())"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class Cluster:
    address: str
    head_node: str
    worker_node: str
    worker_port: int


def node_ids(address: str) -> dict[int, str]:
    """Node manager port → node id of every live node."""
    script = (
        "import json, ray; ray.init(address=%r, log_to_driver=False); "
        "print(json.dumps({n['NodeManagerPort']: n['NodeID'] for n in ray.nodes() if n['Alive']}))"
    ) % address
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    return {int(k): v for k, v in json.loads(out.stdout.strip().splitlines()[-1]).items()}


@pytest.fixture(scope="module")
def cluster():
    port, head_port, worker_port = free_port(), free_port(), free_port()
    # Ray 2.61 refuses to start a cluster without a token; every node and every driver
    # (the quadseek.ray commands below inherit this environment) presents the same one.
    # Older Rays ignore both variables.
    saved = {k: os.environ.get(k) for k in ("RAY_AUTH_MODE", "RAY_AUTH_TOKEN")}
    os.environ.update(RAY_AUTH_MODE="token", RAY_AUTH_TOKEN=secrets.token_hex(32))
    # Lost nodes are noticed within seconds rather than half a minute.
    env = dict(os.environ, RAY_health_check_period_ms="500", RAY_health_check_failure_threshold="4",
               RAY_health_check_timeout_ms="500")
    common = ["--num-cpus=1", "--node-ip-address=127.0.0.1", "--disable-usage-stats"]
    subprocess.run([*RAY, "stop", "--force"], capture_output=True, check=False)
    address = f"127.0.0.1:{port}"
    try:
        subprocess.run([*RAY, "start", "--head", f"--port={port}", f"--node-manager-port={head_port}",
                        "--include-dashboard=false", *common], env=env, check=True, capture_output=True)
        subprocess.run([*RAY, "start", f"--address={address}", f"--node-manager-port={worker_port}",
                        *common], env=env, check=True, capture_output=True)
        ids = node_ids(address)
        assert set(ids) == {head_port, worker_port}, ids
        yield Cluster(address, ids[head_port], ids[worker_port], worker_port)
    finally:
        subprocess.run([*RAY, "stop", "--force"], capture_output=True, check=False)
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def kill_node(node_manager_port: int) -> None:
    """SIGKILLs the raylet serving ``node_manager_port`` and every process it started."""
    parents: dict[int, int] = {}
    raylet = None
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        parents[int(entry.name)] = int(stat.rsplit(")", 1)[1].split()[1])
        if "raylet" in cmdline and f"--node_manager_port={node_manager_port}" in cmdline:
            raylet = int(entry.name)
    assert raylet is not None, "the worker node's raylet"
    doomed = {raylet}
    while True:
        more = {pid for pid, parent in parents.items() if parent in doomed} - doomed
        if not more:
            break
        doomed |= more
    for pid in doomed:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def quadseek_ray(*args: str) -> list[str]:
    return [sys.executable, "-m", "quadseek.ray", *args]


def test_a_sweep_runs_its_trials_on_both_nodes(cluster: Cluster, tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    o = subprocess.run(
        quadseek_ray("sweep", "--address", cluster.address, "--out", str(out),
                     "--grid", "lr=0.0003,0.001,0.003,0.0001", "--chunks", "2", "--asha",
                     "--levels-per-cell", "1",
                     "--env", "1.1", "--envs", "4", "--rollout-steps", "32", "--env-steps", "2048"),
        capture_output=True, text=True, timeout=900, check=False,
    )
    assert o.returncode == 0, o.stdout[-3000:] + o.stderr[-3000:]
    trials = list(csv.DictReader((out / "trials.csv").open()))
    assert len(trials) == 4 and all(t["grid_success_factor"] != "" for t in trials), trials
    assert {t["node"] for t in trials} == {cluster.head_node, cluster.worker_node}, trials
    best = json.loads((out / "best.json").read_text())
    assert best["command"].startswith("quadseek train --env 1.1") and "--lr" in best["command"]
    again = subprocess.run(quadseek_ray("sweep", "--out", str(out), "--grid", "lr=0.001",
                                        "--env-steps", "64"), capture_output=True, text=True)
    assert again.returncode == 2 and "not empty" in again.stderr


def test_the_fan_out_survives_a_lost_node(cluster: Cluster, tmp_path: Path) -> None:
    out = tmp_path / "ued"
    proc = subprocess.Popen(
        quadseek_ray("experiment-ued", "--address", cluster.address, "--out", str(out),
                     "--seeds", "3", "--methods", "dr", "--scale", "0.002",
                     "--levels-per-cell", "1", "--validation-levels", "2", "--levels", str(LEVELS),
                     "--held-out-levels", str(HELD_OUT)),
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        # Every task's "started" line reaches the driver, none folded into another.
        env=dict(os.environ, RAY_DEDUP_LOGS="0"),
    )
    lines, lost = [], None
    for line in proc.stdout:
        lines.append(line)
        if lost is None and f"started on node {cluster.worker_node}" in line:
            lost = line.split(": started")[0].split()[-1]
            kill_node(cluster.worker_port)
    assert proc.wait(timeout=900) == 0, "".join(lines[-60:])
    log = "".join(lines)
    assert lost is not None, f"no run started on the worker node\n{log}"
    assert f"{lost}: done on node {cluster.head_node}" in log, log
    assert log.count(f"{lost}: started") >= 2, "the lost run was retried"
    report = (out / "report.md").read_text()
    assert "| dr |" in report, report
    for seed in range(3):
        assert (out / "eval" / f"dr-s{seed}" / "results.json").exists()
        assert (out / "runs" / f"dr-s{seed}" / "policy.safetensors").exists()


def test_bad_flags_are_refused_before_anything_starts(tmp_path: Path) -> None:
    for args, needle in (
        (("experiment-ued", "--out", str(tmp_path / "ued"), "--methods", "bogus"), "bogus"),
        (("sweep", "--out", str(tmp_path / "sweep"), "--grid", "lr=0.001", "--env-steps", "100",
          "--algo", "sarsa"), "sarsa"),
        (("sweep", "--out", str(tmp_path / "sweep"), "--grid", "lr", "--env-steps", "100"), "FLAG=VALUES"),
    ):
        o = subprocess.run(quadseek_ray(*args), capture_output=True, text=True, check=False)
        assert o.returncode == 2 and needle in o.stderr, o.stderr
        assert o.stderr.count("error:") == 1, o.stderr
    assert not any(tmp_path.iterdir()), "nothing was written"
