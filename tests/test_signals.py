"""Interruptions: Ctrl-C (SIGINT) and SIGTERM stop the work, keep what is done, and exit 130."""

import os
import re
import signal
import subprocess
import sys
import threading
import time

import pytest

from conftest import default_signals
from nogo.maps.runner import read_table

pytestmark = pytest.mark.slow


def start(*args):
    return subprocess.Popen([sys.executable, "-m", "nogo", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, "PYTHONWARNINGS": "ignore"}, preexec_fn=default_signals)


def wait_for(predicate, seconds: float) -> None:
    t0 = time.monotonic()
    while not predicate():
        assert time.monotonic() - t0 < seconds, "timed out waiting"
        time.sleep(0.05)


def rows(folder) -> int:
    f = folder / "map.csv"
    return len(read_table(f, drop_torn_end=True)) if f.is_file() else 0


@pytest.mark.parametrize("workers", ["1", "2"])
def test_ctrl_c_stops_a_ps_map_keeps_its_rows_and_it_resumes(tmp_path, workers):
    pytest.importorskip("casadi")
    # PS from the straight guess on a fine mesh: about 0.3 s a start, so the 100 starts take seconds and the
    # signal comes while the map runs (on the default mesh a loaded machine mapped them all, in chunks, before)
    args = ["map", "--method", "ps", "--init", "straight", "--n-intervals", "24", "--n-nodes", "12", "--spacing",
            "100", "--workers", workers, "--out", str(tmp_path / "m")]
    proc = start(*args)
    wait_for(lambda: rows(tmp_path / "m") >= 20, 60)
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130 and "Traceback" not in err, err
    # it stopped soon, and before the end (the rows kept); the bound is loose: with two workers the pool's
    # shutdown took 5.8 s on a slow day here, and once over 10 s
    assert time.monotonic() - t0 < 20
    kept = rows(tmp_path / "m")
    assert 20 <= kept < 100  # of the 100 starts outside the zone and the goal's neighbourhood
    done = subprocess.run([sys.executable, "-m", "nogo", *args], capture_output=True, text=True)
    assert done.returncode == 0 and rows(tmp_path / "m") == 100


def test_ctrl_c_stops_one_ps_plan():
    pytest.importorskip("casadi")
    proc = start("plan", "--method", "ps", "--n-intervals", "60", "--n-nodes", "16", "--init", "straight")
    time.sleep(4.0)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130 and "Traceback" not in err, err


class _Collect(threading.Thread):
    """Reads a child's stream as it comes (the progress bar rewrites one line, so lines never end)."""

    def __init__(self, stream):
        super().__init__(daemon=True)
        self.fd, self.text = stream.fileno(), ""
        self.start()

    def run(self) -> None:
        while chunk := os.read(self.fd, 4096):
            self.text += chunk.decode(errors="replace")


def test_sigterm_saves_training_like_ctrl_c(tmp_path):
    pytest.importorskip("stable_baselines3")
    out = tmp_path / "a.zip"
    proc = start("train", "--budget-steps", "200000", "--out", str(out))
    err = _Collect(proc.stderr)
    # the signal once the progress bar shows steps taken (a fixed 12 s was too short on a loaded machine,
    # where starting took longer)
    wait_for(lambda: max(map(int, re.findall(r"(\d+)/200000", err.text)), default=0) > 0, 180)
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=60)
    err.join(timeout=10)
    assert proc.returncode == 130 and "Traceback" not in err.text, err.text
    from nogo.rl.agent import read_info
    stage = read_info(out).stages[-1]
    assert stage.stopped == "interrupted" and 0 < stage.env_steps < 200000


def _stops_within(proc, sig, seconds: float = 5.0) -> str:
    """Send ``sig``; the command must exit 130 within ``seconds``, without a traceback."""
    t0 = time.monotonic()
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    took = time.monotonic() - t0
    assert proc.returncode == 130 and "Traceback" not in err, err[-2000:]
    assert took < seconds, f"took {took:.1f} s"
    return err


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_a_large_ps_mesh_within_seconds(sig):
    """IPOPT does not look at signals: the command exits all the same."""
    pytest.importorskip("casadi")
    proc = start("plan", "--method", "ps", "--n-intervals", "400", "--n-nodes", "60", "--max-seconds", "600")
    time.sleep(6.0)
    _stops_within(proc, sig)


def test_ctrl_c_stops_a_step_vehicle_map_on_workers_within_seconds(tmp_path):
    proc = start("map", "--method", "step-optimum", "--spacing", "10", "--workers", "2", "--out", str(tmp_path / "m"))
    wait_for(lambda: rows(tmp_path / "m") >= 10, 120)
    _stops_within(proc, signal.SIGINT)


def test_sigterm_stops_reproduce_and_its_training_workers_within_seconds(tmp_path):
    pytest.importorskip("stable_baselines3")
    proc = start("reproduce", "--quick", "--out", str(tmp_path / "r"))
    err = _Collect(proc.stderr)
    wait_for(lambda: (tmp_path / "r" / "agents").is_dir() and any((tmp_path / "r" / "agents").iterdir()), 240)
    children = _children(proc.pid)
    assert children, "the trainings run in worker processes"
    proc.send_signal(signal.SIGTERM)
    t0 = time.monotonic()
    proc.wait(timeout=60)
    assert proc.returncode == 130 and time.monotonic() - t0 < 5, err.text[-2000:]
    wait_for(lambda: not any(_alive(c) for c in children), 5)  # no training left running


def test_a_killed_map_leaves_no_worker_holding_its_lock(tmp_path):
    """kill -9 of the command: its pool workers die with it, so the map's lock is free and the rerun resumes."""
    out = tmp_path / "m"
    args = ["map", "--method", "step-optimum", "--spacing", "10", "--workers", "2", "--out", str(out)]
    proc = start(*args)
    wait_for(lambda: rows(out) >= 10, 120)
    children = _children(proc.pid)
    assert children
    proc.kill()
    proc.wait(timeout=30)
    wait_for(lambda: not any(_alive(c) for c in children), 5)
    again = start(*args)
    wait_for(lambda: rows(out) > 10 or again.poll() is not None, 120)
    assert again.poll() is None or again.returncode == 0, again.communicate()[1]
    again.send_signal(signal.SIGINT)
    _, err = again.communicate(timeout=60)
    assert "is being written by" not in err


def _children(pid: int) -> list[int]:
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            return [int(c) for c in f.read().split()]
    except OSError:
        return []


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def test_ctrl_c_stops_a_long_critic_search_within_seconds(tmp_path):
    """The agents' compiled closed loop does not look at signals: the command exits all the same."""
    pytest.importorskip("stable_baselines3")
    from nogo.rl.config import TrainConfig
    from nogo.rl.train import train
    from nogo.scenario import Scenario
    agent = train(Scenario(), TrainConfig(budget_steps=160, learning_starts=80, eval_every=160, buffer_size=500,
                                          batch_size=16), tmp_path / "a.zip")
    proc = start("map", "--method", "ddpg", "--agent", str(agent.path), "--critic-search", "1000", "--spacing", "4",
                 "--out", str(tmp_path / "m"))
    time.sleep(8.0)
    assert proc.poll() is None, "the search ended before the signal"
    _stops_within(proc, signal.SIGINT)


def test_spawned_workers_die_with_their_parent_too():
    """A pool started anew (``worker_pool(fresh=True)``, for work that must not inherit torch's threads) is no
    orphan after kill -9 of its parent."""
    code = ("import time\nfrom nogo.processes import worker_pool\npool = worker_pool(1, fresh=True)\n"
            "pool.submit(time.sleep, 60)\ntime.sleep(60)\n")
    proc = subprocess.Popen([sys.executable, "-c", code])
    wait_for(lambda: any(_alive(c) for c in _children(proc.pid)), 60)
    time.sleep(1)
    children = [c for c in _children(proc.pid) if _alive(c)]
    proc.kill()
    proc.wait(timeout=30)
    wait_for(lambda: not any(_alive(c) for c in children), 5)
