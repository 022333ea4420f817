"""Interruptions: Ctrl-C (SIGINT) and SIGTERM stop the work, keep what is done, and exit 130."""

import os
import re
import signal
import subprocess
import sys
import threading
import time

import pytest

from nogo.maps.runner import read_table

pytestmark = pytest.mark.slow


def _default_signals() -> None:
    """A job started in the background inherits SIGINT ignored (so would Python): give the child the default,
    as a terminal's foreground job has."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def start(*args):
    return subprocess.Popen([sys.executable, "-m", "nogo", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, "PYTHONWARNINGS": "ignore"}, preexec_fn=_default_signals)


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
    # PS from the straight guess: about 40 ms a start, so the 100 starts take seconds and the signal comes while
    # the map runs (from the exact guess a fast machine mapped them all, in chunks, before it came)
    args = ["map", "--method", "ps", "--init", "straight", "--spacing", "100", "--workers", workers, "--out",
            str(tmp_path / "m")]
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
