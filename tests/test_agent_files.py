"""Agent files hold no code: the learner round-trips exactly through safetensors, JSON and npz, and a file of the
older pickled layout whose pickles would write a marker file is refused by every command unless trusted."""

from __future__ import annotations

import base64
import json
import pickle
import zipfile

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("safetensors")

from conftest import default_signals
from nogo.cli import main
from nogo.errors import NogoError
from nogo.rl.agent import META_NAME, buffer_path, convert_agent, load_agent, pickled_buffer_path
from nogo.rl.config import TrainConfig
from nogo.rl.files import BUFFER_ARRAYS, is_pickled
from nogo.rl.train import resume, train
from nogo.scenario import Scenario

TINY = dict(budget_steps=320, learning_starts=160, eval_every=160, buffer_size=5000, batch_size=64)


@pytest.fixture(scope="module")
def agent(tmp_path_factory):
    return train(Scenario(), TrainConfig(seed=5, **TINY), tmp_path_factory.mktemp("files") / "a.zip")


class _Marker:
    """A pickle that, when loaded, creates the file ``path`` (as any code could)."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, "w"))


def _pickled_agent(agent, path, marker):
    """``agent`` in the older layout (SB3's own save and a pickled buffer), both pickles armed with ``marker``."""
    agent.model.save(path)
    with zipfile.ZipFile(path) as z:
        members = {n: z.read(n) for n in z.namelist()}
    data = json.loads(members["data"])
    data["policy_class"][":serialized:"] = base64.b64encode(pickle.dumps(_Marker(marker))).decode()
    members["data"] = json.dumps(data).encode()
    members[META_NAME] = zipfile.ZipFile(agent.path).read(META_NAME)
    with zipfile.ZipFile(path, "w") as z:
        for name, content in members.items():
            z.writestr(name, content)
    pickled_buffer_path(path).write_bytes(pickle.dumps(_Marker(marker)))
    return path


def _state(model):
    return {"policy": model.policy.state_dict(), "actor.optimizer": model.actor.optimizer.state_dict(),
            "critic.optimizer": model.critic.optimizer.state_dict()}


def test_a_saved_agent_loads_exactly_and_holds_no_pickle(agent):
    with zipfile.ZipFile(agent.path) as z:
        names = set(z.namelist())
    assert names == {META_NAME, "learner.json", "learner.safetensors"} and not is_pickled(agent.path)
    with zipfile.ZipFile(buffer_path(agent.path)) as z:  # npz: arrays only, no object arrays
        assert all(n.endswith(".npy") for n in z.namelist())
    loaded = load_agent(agent.path)
    a, b = _state(agent.model), _state(loaded.model)
    for (k, x), (k2, y) in zip(a["policy"].items(), b["policy"].items(), strict=True):
        assert k == k2 and np.array_equal(x.numpy(), y.numpy())
    for name in ("actor.optimizer", "critic.optimizer"):
        for i, st in a[name]["state"].items():
            for k, v in st.items():
                assert np.array_equal(v.numpy(), b[name]["state"][i][k].numpy())
        assert a[name]["param_groups"] == b[name]["param_groups"]
    assert loaded.model.num_timesteps == agent.model.num_timesteps == 320
    assert loaded.model._n_updates == agent.model._n_updates > 0
    plans = [a.policy(np.zeros((3, a.policy.n_inputs))) for a in (agent, loaded)]
    assert np.array_equal(*plans)


def test_the_replay_buffer_round_trips_and_a_damaged_one_is_one_clear_line(agent, tmp_path):
    from nogo.rl.agent import load_buffer
    loaded = load_agent(agent.path)
    load_buffer(loaded, agent.path)
    src, dst = agent.model.replay_buffer, loaded.model.replay_buffer
    assert (dst.pos, dst.full) == (src.pos, src.full) and src.pos > 0
    for name in BUFFER_ARRAYS:
        assert np.array_equal(getattr(src, name), getattr(dst, name))
    bad = tmp_path / "b.zip"
    bad.write_bytes(agent.path.read_bytes())
    with zipfile.ZipFile(buffer_path(agent.path)) as z, zipfile.ZipFile(buffer_path(bad), "w") as w:
        for n in z.namelist():
            w.writestr(n, z.read(n) if n != "actions.npy" else b"x")
    with pytest.raises(NogoError, match="replay buffer is corrupt or cut short"):
        load_buffer(load_agent(bad), bad)
    np.savez(buffer_path(bad), pos=np.int64(3), full=np.bool_(False),
             **{n: np.zeros((3, 9, 9)) for n in BUFFER_ARRAYS})
    with pytest.raises(NogoError, match="replay buffer's observations has shape"):
        load_buffer(load_agent(bad), bad)


def test_damaged_learner_parts_are_one_clear_line(agent, tmp_path):
    for member, content in (("learner.json", b"{not json"), ("learner.json", b'{"format": 99}'),
                            ("learner.safetensors", b"\x00" * 12), ("learner.json", b'{"format": 2}')):
        bad = tmp_path / "bad.zip"
        with zipfile.ZipFile(agent.path) as z, zipfile.ZipFile(bad, "w") as w:
            for n in z.namelist():
                w.writestr(n, content if n == member else z.read(n))
        with pytest.raises(NogoError, match="cannot load the networks"):
            load_agent(bad)


@pytest.mark.slow  # about 10 s: every command that reads an agent
def test_no_command_runs_the_code_in_a_pickled_agent_file(agent, tmp_path, capsys):
    marker = tmp_path / "MARKER"
    old = _pickled_agent(agent, tmp_path / "old.zip", marker)
    assert is_pickled(old)
    commands = [["plan", "--method", "ddpg", "--agent", str(old)],
                ["plan", "--method", "ddpg+ps", "--agent", str(old)],
                ["map", "--method", "ddpg", "--agent", str(old), "--spacing", "200", "--out", str(tmp_path / "m")],
                ["plot-episode", "--agent", str(old), "--out", str(tmp_path / "e.png")],
                ["train", "--resume", str(old), "--budget-steps", "160"]]
    for argv in commands:
        assert main(argv) == 2, argv
        assert "older agent layout, which is pickled" in capsys.readouterr().err
        assert not marker.exists(), argv
    with pytest.raises(SystemExit) as exc:  # --trust is required
        main(["convert-agent", str(old)])
    assert exc.value.code == 2
    assert not marker.exists()
    with pytest.raises(NogoError, match="pickled"):
        resume(old, budget_steps=160)
    assert not marker.exists()
    # trusted, the same file does run its pickle: the test above could fail
    with pytest.raises(NogoError), pytest.warns(UserWarning, match="unpickling"):
        load_agent(old, trust=True)
    assert marker.exists()


@pytest.mark.slow  # about 5 s
def test_a_trusted_old_agent_converts_to_the_layout_without_code(agent, tmp_path, capsys):
    old = tmp_path / "old.zip"
    agent.model.save(old)
    with zipfile.ZipFile(old, "a") as z:
        z.writestr(META_NAME, zipfile.ZipFile(agent.path).read(META_NAME))
    agent.model.save_replay_buffer(pickled_buffer_path(old))
    assert main(["plan", "--method", "ddpg", "--agent", str(old)]) == 2
    with pytest.warns(UserWarning, match="unpickling"):
        assert main(["plan", "--method", "ddpg", "--agent", str(old), "--trust", "--json"]) == 0
    with pytest.warns(UserWarning, match="unpickling"):
        assert main(["convert-agent", str(old), "--trust"]) == 0
    assert not is_pickled(old) and not pickled_buffer_path(old).exists() and buffer_path(old).is_file()
    converted, obs = load_agent(old), np.ones((2, agent.policy.n_inputs))
    assert np.array_equal(converted.policy(obs), agent.policy(obs))
    with pytest.raises(NogoError, match="nothing to convert"):
        convert_agent(old)
    more = resume(old, budget_steps=160)
    assert more.model.num_timesteps == 480


def test_an_existing_agent_is_never_overwritten_without_force(agent, tmp_path, capsys):
    out = tmp_path / "x.zip"
    out.write_bytes(agent.path.read_bytes())
    before = out.read_bytes()
    tiny = ["--budget-steps", "160", "--learning-starts", "80", "--eval-every", "160", "--buffer-size", "2000",
            "--no-progress"]
    assert main(["train", "--out", str(out), *tiny]) == 2
    assert "already holds an agent" in capsys.readouterr().err and out.read_bytes() == before
    assert main(["train", "--resume", str(agent.path), "--out", str(out), *tiny[:2]]) == 2
    assert out.read_bytes() == before
    assert main(["train", "--out", str(out), "--force", *tiny]) == 0
    assert out.read_bytes() != before and load_agent(out).info.env_steps == 160


@pytest.mark.slow  # about 8 s: two real processes
def test_two_trainings_into_one_file_the_second_is_refused(tmp_path):
    import subprocess
    import sys
    import time
    out = tmp_path / "a.zip"
    argv = [sys.executable, "-m", "nogo", "train", "--out", str(out), "--budget-steps", "100000", "--no-progress",
            "--eval-every", "100000"]  # no evaluation, so no early stop: the first trains until interrupted
    first = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             preexec_fn=default_signals)
    lock = tmp_path / ".a.zip.lock"
    deadline = time.monotonic() + 60
    while not (lock.is_file() and str(first.pid) in lock.read_text()) and time.monotonic() < deadline:
        time.sleep(0.1)
    second = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    first.send_signal(2)
    first.communicate(timeout=60)
    assert second.returncode == 2, second.stderr
    assert f"is being written by process {first.pid}" in second.stderr and "Traceback" not in second.stderr
    assert first.returncode == 130 and load_agent(out).info.stages[-1].stopped == "interrupted"


def test_resuming_a_missing_agent_writes_nothing(tmp_path):
    with pytest.raises(NogoError, match="not found"):
        resume(tmp_path / "missing.zip")
    assert list(tmp_path.iterdir()) == []
