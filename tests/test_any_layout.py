"""The any-layout agent: training on a new layout each episode, planning on scenarios it never saw, and
``nogo evaluate`` on the held-out stream."""

import dataclasses
import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from nogo.cli import main
from nogo.envs.reward import step_reward
from nogo.errors import NogoError
from nogo.layouts import HELD_OUT, TUNING, random_layouts, training_rng
from nogo.planners import plan, plan_many
from nogo.reference import own_reference
from nogo.report.held_out import evaluate_agent
from nogo.rl.config import TrainConfig, new_agent_config
from nogo.rl.layout_vec_env import LayoutVecEnv
from nogo.rl.observation import observe
from nogo.rl.train import evaluation_cases, resume, train
from nogo.scenario import Scenario, Zone, builtin_scenario
from nogo.vehicles.step import step_vehicle

TINY = dict(budget_steps=640, learning_starts=160, eval_every=320, buffer_size=5000, batch_size=64, n_envs=4,
            n_eval_starts=4, net_arch=(32, 32), action_search=0)


@pytest.fixture(scope="module")
def any_agent(tmp_path_factory):
    out = tmp_path_factory.mktemp("agents") / "any.zip"
    return train(Scenario(), new_agent_config("any-layout", seed=5, **TINY), out)


def test_the_vec_env_plays_each_episode_on_its_own_layout_and_the_seed_repeats_them():
    def episodes(seed):
        env = LayoutVecEnv(Scenario(), TrainConfig().training_reward, n_envs=3, max_steps=4, seed=seed)
        env.reset()
        seen = [tuple(s.zones) for s in env.scenarios]
        for _ in range(8):
            env.step(np.zeros((3, 1)))
            seen += [tuple(s.zones) for s in env.scenarios]
        return env, seen

    env, seen = episodes(1)
    assert len(set(seen)) >= 6  # every episode (of 4 steps at most) a new layout
    assert seen == episodes(1)[1] and seen != episodes(2)[1]
    assert env.observation_space.shape == (40,)


def test_the_vec_env_steps_rewards_and_observes_each_env_in_its_own_layout():
    reward = TrainConfig().training_reward
    env = LayoutVecEnv(Scenario(), reward, n_envs=2, max_steps=50, seed=3)
    env.reset()
    before = env.pos.copy(), env.phi.copy()
    actions = np.array([[0.1], [-0.2]])
    layouts = list(env.scenarios)
    assert layouts[0].zones != layouts[1].zones
    obs, r, done, _ = env.step(actions)
    assert not done.any()  # one step from a start clear of the zones by a step ends nowhere
    for i, s in enumerate(layouts):
        o = step_vehicle(s).step(before[0][i:i + 1], before[1][i:i + 1], actions[i])
        np.testing.assert_allclose(env.pos[i], o.positions[0])
        np.testing.assert_array_equal(obs[i], observe(s, env.pos[i:i + 1], env.phi[i:i + 1], "nearest")[0])
        assert r[i] == pytest.approx(step_reward(reward, s, o.positions, o.actions, o.events, [False])[0], rel=1e-6)


def test_training_layouts_never_meet_the_evaluation_or_held_out_layouts():
    env = LayoutVecEnv(Scenario(), TrainConfig().training_reward, n_envs=30, seed=0)
    env.reset()
    train_zones = {tuple(s.zones) for s in env.scenarios}
    rng = training_rng(0)
    assert train_zones == {tuple(env.layouts.draw(rng).zones) for _ in range(30)}
    others = random_layouts(30, 0, TUNING) + random_layouts(30, 0, HELD_OUT)
    assert not train_zones & {tuple(s.zones) for s in others}


def test_the_preset_is_validated_and_evaluates_on_tuning_layouts():
    with pytest.raises(NogoError, match="observes 'nearest'"):
        new_agent_config("any-layout", observation="zones")
    cfg = new_agent_config("any-layout", n_eval_starts=3)
    assert cfg.agent == "any-layout" and cfg.observation == "nearest"
    cases = evaluation_cases(Scenario(), cfg)
    assert [c.scenario.zones for c in cases] == [s.zones for s in random_layouts(3, cfg.seed, TUNING)]
    assert all(len(c.starts) == 4 and np.array_equal(c.starts[0], c.scenario.start) for c in cases)
    assert [c.starts.tolist() for c in cases] == [c.starts.tolist() for c in evaluation_cases(Scenario(), cfg)]


@pytest.mark.slow
def test_an_any_layout_agent_plans_on_a_scenario_it_never_saw_and_refuses_other_dynamics(any_agent):
    unseen = Scenario(name="unseen", start=(-500.0, 300.0), goal=(450.0, -350.0),
                      zones=(Zone((0.0, 0.0), 120.0), Zone((200.0, 100.0), 90.0)))
    p = plan(unseen, "ddpg", agent=any_agent)
    assert p.method == "ddpg" and len(p.points) >= 2  # judged like every plan, success or not
    many = [builtin_scenario(n) for n in ("three_zones", "separate")]
    assert all(len(plan_many(s, [s.start], "ddpg", agent=any_agent)) == 1 for s in many)
    with pytest.raises(NogoError, match="differs in speed"):
        plan(dataclasses.replace(unseen, speed=150.0), "ddpg", agent=any_agent)
    six = dataclasses.replace(unseen, zones=tuple(Zone((-400.0 + 160 * k, 450.0), 40.0) for k in range(6)))
    assert plan(six, "ddpg", agent=any_agent).method == "ddpg"  # past five zones it sees the nearest five
    from nogo.maps.runner import MapSpec, run_map
    m = run_map(builtin_scenario("three_zones"), MapSpec("ddpg", spacing=250.0, options={"agent": str(any_agent.path)}))
    assert len(m.rows) > 5


@pytest.mark.slow
def test_an_any_layout_agent_resumes_with_its_kind(any_agent, tmp_path):
    import shutil
    path = tmp_path / "a.zip"
    shutil.copy(any_agent.path, path)
    shutil.copy(any_agent.path.with_name("any.buffer.npz"), tmp_path / "a.buffer.npz")
    again = resume(path, budget_steps=160)
    assert again.info.train_config.agent == "any-layout" and len(again.info.stages) == 2


@pytest.mark.slow
def test_evaluate_counts_the_feasible_starts_reached_as_an_independent_count_does(any_agent):
    result = evaluate_agent(any_agent, 2, 7, spacing=250.0)
    assert len(result.layouts) == 2
    for score, s in zip(result.layouts, random_layouts(2, 7, HELD_OUT), strict=True):
        assert score.scenario.zones == s.zones
        refs = own_reference(s, "ddpg", starts=score.points)
        feasible = [r.cls == "feasible" for r in refs]
        agent = plan_many(s, score.points, "ddpg", agent=any_agent)
        pursuit = plan_many(s, score.points, "pursuit")
        assert score.feasible == sum(feasible)
        assert score.agent.reached == sum(f and p.success for f, p in zip(feasible, agent, strict=True))
        assert score.pursuit.reached == sum(f and p.success for f, p in zip(feasible, pursuit, strict=True))
        assert score.agent.beyond == 0 and score.pursuit.beyond == 0  # nothing beyond the proven classes
    total = sum(s.agent.reached for s in result.layouts) / sum(s.feasible for s in result.layouts)
    assert result.share() == pytest.approx(total)
    assert result.worst_decile() == pytest.approx(min(s.share() for s in result.layouts))


@pytest.mark.slow
def test_evaluate_refuses_a_per_layout_agent_and_bad_input(any_agent, tmp_path, capsys):
    from tests.test_rl import TINY as PLAIN
    plain = train(Scenario(), TrainConfig(seed=1, **PLAIN), tmp_path / "plain.zip")
    with pytest.raises(NogoError, match="takes an any-layout agent"):
        evaluate_agent(plain, 1, 0)
    assert main(["evaluate", "--agent", str(plain.path), "--layouts", "1"]) == 2
    assert "any-layout agent" in capsys.readouterr().err
    assert main(["evaluate", "--agent", str(tmp_path / "none.zip")]) == 2
    capsys.readouterr()
    assert main(["evaluate", "--agent", str(plain.path), "--spacing", "-1"]) == 2
    with pytest.raises(NogoError, match="nothing to evaluate"):
        evaluate_agent(any_agent, 0, 0)
    for bad in (["--layouts", "-2"], ["--seed", "x"]):
        with pytest.raises(SystemExit) as stop:
            main(["evaluate", "--agent", str(plain.path), *bad])
        assert stop.value.code == 2


@pytest.mark.slow
def test_nogo_evaluate_writes_the_table_the_json_and_the_figure(any_agent, tmp_path, capsys):
    figure = tmp_path / "worst.png"
    args = ["evaluate", "--agent", str(any_agent.path), "--layouts", "2", "--seed", "3", "--spacing", "300",
            "--executor", "serial"]
    assert main([*args, "--figure", str(figure)]) == 0
    out = capsys.readouterr().out
    assert "layout-1-3-0" in out and "pursuit:" in out and figure.stat().st_size > 0
    assert main([*args, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert {"agent", "pursuit", "layouts"} <= set(data) and len(data["layouts"]) == 2
    assert 0 <= data["agent"]["share"] <= 1


@pytest.mark.slow
def test_train_any_layout_from_the_cli(tmp_path, capsys):
    out = tmp_path / "cli.zip"
    assert main(["train", "--agent", "any-layout", "--out", str(out), "--budget-steps", "200",
                 "--learning-starts", "100", "--n-envs", "2", "--n-eval-starts", "2", "--eval-every", "100",
                 "--net-arch", "16", "16", "--action-search", "0", "--no-progress"]) == 0
    assert "agent saved" in capsys.readouterr().out
    assert main(["plan", "--method", "ddpg", "--agent", str(out), "--scenario", "three_zones"]) in (0, 1)
    assert "three_zones" in capsys.readouterr().out


@pytest.mark.slow
def test_the_combined_method_from_an_any_layout_agent_on_an_unseen_layout(any_agent):
    s = random_layouts(1, 11, HELD_OUT)[0]
    exact = plan(s, "exact")
    combined = plan(s, "ddpg+ps", agent=str(any_agent.path))
    assert combined.success and combined.length <= exact.length * (1 + 1e-3)
    alone = plan(s, "ddpg+ps", agent=str(any_agent.path), oracle="none")
    assert alone.method == "ddpg+ps" and (not alone.success or alone.length >= exact.length * (1 - 1e-6))
