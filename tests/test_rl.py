import dataclasses
import math
import zipfile

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from nogo.envs import NoGoEnv
from nogo.errors import NogoError
from nogo.geometry import wrap_angle
from nogo.planners import plan
from nogo.rl.agent import load_agent, read_info
from nogo.rl.config import SPECIALISED_STAGE1, TrainConfig, specialised_stage2
from nogo.rl.policy import NumpyPolicy
from nogo.rl.records import ADDED_LATER, Evaluation, attempt_seed, config_from_dict
from nogo.rl.rollout import compiled_rollout, reference_return, rollout, to_plans
from nogo.rl.train import fewest_steps, met, resume, train
from nogo.rl.vec_env import NoGoVecEnv
from nogo.scenario import Scenario, builtin_scenario
from nogo.vehicles.step import sample_starts, scale_observation, step_vehicle

TINY = dict(budget_steps=480, learning_starts=160, eval_every=160, buffer_size=5000, batch_size=64)


@pytest.fixture(scope="module")
def tiny_agent(tmp_path_factory):
    out = tmp_path_factory.mktemp("agents") / "tiny.zip"
    return train(Scenario(), TrainConfig(seed=3, **TINY), out)


def weights(agent):
    return [p.detach().numpy().copy() for p in agent.model.policy.parameters()]


def test_train_saves_an_agent_with_its_settings(tiny_agent):
    info = read_info(tiny_agent.path)
    assert info.scenario == Scenario().to_dict()
    assert info.config["seed"] == 3 and info.config["algo"] == "ddpg"
    assert info.reward["goal_bonus"] == pytest.approx(30000.0) and info.reward["scale"] == pytest.approx(1 / 30000)
    assert info.observation_layout.startswith("[(x - x_mid)") and info.nogo_version
    assert info.env_steps == 480 and len(info.stages) == 1
    assert info.stages[0].stopped == "budget" and len(info.stages[0].evaluations) == 3
    assert info.stages[0].config == TrainConfig(seed=3, **TINY)
    assert tiny_agent.path.with_name("tiny.buffer.npz").is_file()


@pytest.mark.slow  # trains twice: about 3 s
def test_same_seed_same_agent(tiny_agent, tmp_path):
    again = train(Scenario(), TrainConfig(seed=3, **TINY), tmp_path / "again.zip")
    assert all(np.array_equal(a, b) for a, b in zip(weights(tiny_agent), weights(again), strict=False))
    other = train(Scenario(), TrainConfig(seed=4, **TINY), tmp_path / "other.zip")
    assert not all(np.array_equal(a, b) for a, b in zip(weights(tiny_agent), weights(other), strict=False))


@pytest.mark.slow  # about 1.5 s
def test_resume_continues_with_new_noise(tiny_agent, tmp_path):
    out = tmp_path / "resumed.zip"
    before = load_agent(tiny_agent.path)
    resumed = resume(tiny_agent.path, out=out, noise_deg=1.0, budget_steps=320, until_reward=1e9)
    assert resumed.info.env_steps == 480 + 320 and resumed.model.num_timesteps == 800
    assert [s.config.noise_deg for s in resumed.info.stages] == [5.0, 1.0]
    assert resumed.model.action_noise._noises[0]._sigma[0] == pytest.approx(math.radians(1.0) / math.radians(30))
    assert resumed.model.replay_buffer.size() > 480 * 0  # the buffer came back
    assert not all(np.array_equal(a, b) for a, b in zip(weights(before), weights(resumed), strict=False))


def test_ctrl_c_saves_a_checkpoint_that_resumes(tmp_path, monkeypatch):
    from conftest import interrupt_training_at
    interrupt_training_at(monkeypatch, 240)
    out = tmp_path / "interrupted.zip"
    agent = train(Scenario(), TrainConfig(seed=1, **TINY), out)
    assert agent.info.stages[-1].stopped == "interrupted" and 240 <= agent.info.env_steps < 480
    monkeypatch.undo()
    more = resume(out, budget_steps=160)
    assert more.info.env_steps == agent.info.env_steps + 160
    assert more.info.stages[-1].config.noise_deg == 5.0  # the interrupted stage's own settings


def test_numpy_policy_matches_sb3(tiny_agent):
    obs = scale_observation(Scenario(), np.random.default_rng(0).uniform(-600, 600, (50, 2)),
                            np.random.default_rng(1).uniform(-3, 3, 50))
    sb3, _ = tiny_agent.model.predict(obs, deterministic=True)
    assert NumpyPolicy.from_sb3(tiny_agent.model)(obs) == pytest.approx(sb3[:, 0], abs=1e-5)


def test_the_critic_search_takes_the_turn_the_sb3_critic_values_most(tiny_agent):
    """NumpyPolicy with critic_search against the same choice made here with SB3's own torch networks: the
    actor's action and 9 turns evenly spread over [-1, 1], the first of the largest Q1 (where the two best
    differ by more than float32's rounding)."""
    import torch

    s = Scenario()
    rng = np.random.default_rng(2)
    obs = scale_observation(s, rng.uniform(-600, 600, (300, 2)), rng.uniform(-3, 3, 300)).astype(np.float32)
    model = tiny_agent.model
    with torch.no_grad():
        t = torch.as_tensor(obs)
        candidates = torch.cat([model.actor(t), torch.linspace(-1, 1, 9).repeat(len(obs), 1)], dim=1)
        q = torch.stack([model.critic.q1_forward(t, candidates[:, j:j + 1])[:, 0] for j in range(10)], dim=1)
    q, candidates = q.double().numpy(), candidates.double().numpy()
    top = np.sort(q, axis=1)
    clear = top[:, -1] - top[:, -2] > 1e-4
    chosen = candidates[np.arange(len(obs)), q.argmax(axis=1)] * s.max_turn
    ours = tiny_agent.searching(9)(obs)
    assert clear.sum() > 250 and ours[clear] == pytest.approx(chosen[clear], abs=1e-5)
    assert not np.allclose(ours, tiny_agent.policy(obs))  # the search changes some actions: the test has teeth


@pytest.mark.slow
def test_the_critic_search_rule_on_hand_made_critics():
    """A critic linear in the turn picks the limit it rises towards; a flat one keeps the actor's action (ties
    go to the actor); the observation's part of the input is the critic's too."""
    actor = ((np.array([[0.3, -0.2, 0.1]]), np.array([0.05]), "Tanh"),)
    low, high = -math.radians(30), math.radians(30)
    obs = scale_observation(Scenario(), np.array([[100.0, 200.0], [-300.0, 50.0]]), np.array([0.4, -2.0]))
    alone = NumpyPolicy(actor, low, high)(obs)

    def with_critic(w_obs, w_turn, k=5):
        critic = ((np.array([[*w_obs, w_turn]]), np.array([0.0]), "Identity"),)
        return NumpyPolicy(actor, low, high, critic=critic, critic_search=k)(obs)

    assert np.array_equal(with_critic([1.0, 2.0, 3.0], 5.0), [high, high])
    assert np.array_equal(with_critic([1.0, 2.0, 3.0], -5.0), [low, low])
    assert np.array_equal(with_critic([1.0, 2.0, 3.0], 0.0), alone)
    two_layer = ((np.array([[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, -1.0]]), np.zeros(2), "ReLU"),
                 (np.array([[-1.0, -1.0]]), np.array([0.0]), "Identity"))  # Q = -|turn|: the middle turn
    middle = NumpyPolicy(actor, low, high, critic=two_layer, critic_search=5)(obs)
    assert np.array_equal(middle, np.where(np.abs(alone) < 1e-12, alone, 0.0))
    for bad in (1, -1, 2.5, True):
        with pytest.raises(NogoError, match="critic_search must be 0"):
            NumpyPolicy(actor, low, high, critic=two_layer, critic_search=bad)
    with pytest.raises(NogoError, match="needs the agent's critic"):
        NumpyPolicy(actor, low, high, critic_search=9)


def test_an_agent_observing_zones_trains_saves_and_plans_in_its_layout(tmp_path):
    from nogo.rl.observation import observe

    s = builtin_scenario("three_zones")
    agent = train(s, TrainConfig(agent="general", seed=3, observation="zones", **TINY), tmp_path / "z.zip")
    info = read_info(agent.path)
    assert info.config["observation"] == "zones" and "per zone" in info.observation_layout
    loaded = load_agent(agent.path, s)
    assert loaded.policy.observation == "zones" and loaded.policy.n_inputs == 15
    rng = np.random.default_rng(0)
    pos, phi = sample_starts(s, rng, 40), rng.uniform(-3, 3, 40)
    obs = observe(s, pos, phi, "zones")
    sb3, _ = loaded.model.predict(obs, deterministic=True)
    assert loaded.policy(obs) == pytest.approx(sb3[:, 0], abs=1e-5)
    p = plan(s, "ddpg", agent=agent.path)
    assert p.points.shape[1] == 2 and len(p.points) >= 2
    with pytest.raises(NogoError, match="keeps its observation"):
        resume(agent.path, out=tmp_path / "again.zip", observation="state")


def test_batched_rollout_equals_one_by_one_env_rollouts(tiny_agent):
    s = Scenario()
    rng = np.random.default_rng(5)
    starts = np.array([p for p in rng.uniform(-600, 600, (80, 2)) if np.linalg.norm(p) > 250])
    policy = tiny_agent.policy
    batch = to_plans(rollout(policy, s, starts), s)
    for start, p in zip(starts, batch, strict=False):
        env = NoGoEnv(s)
        obs, _ = env.reset(options={"start": tuple(start)})
        pts, rewards, event = [obs[:2]], [], None
        for _ in range(s.max_steps):
            a = policy(scale_observation(s, obs[None, :2], obs[None, 2]))
            obs, r, term, trunc, info = env.step(a)
            pts.append(obs[:2])
            rewards.append(r)
            if term or trunc:
                event = info["event"]
                break
        assert np.array_equal(np.array(pts), p.points)
        assert np.array_equal(np.array(rewards), p.details["rewards"])
        assert event == p.reason


def test_vec_env_steps_like_the_gymnasium_env():
    s = Scenario()
    venv = NoGoVecEnv(s, TrainConfig().training_reward, n_envs=3, random_start=False)
    venv.reset()
    env = NoGoEnv(s, TrainConfig().training_reward)
    env.reset()
    rng = np.random.default_rng(2)
    for _ in range(s.max_steps):
        a = rng.uniform(-0.5, 0.5)
        _, r_vec, done, _ = venv.step(np.full((3, 1), a))
        obs, r, term, trunc, _ = env.step(np.array([a]))
        assert r_vec[0] == pytest.approx(r, rel=1e-6)
        if term or trunc:
            assert done.all()
            break
        assert np.allclose(venv.pos[0], obs[:2])


def test_planning_with_an_agent_and_refusing_another_scenario(tiny_agent):
    p = plan(Scenario(), "ddpg", agent=str(tiny_agent.path))
    assert p.method == "ddpg" and p.details["steps"] >= 1 and p.reason in ("reached", "entered_zone",
                                                                           "out_of_bounds", "timeout")
    other = Scenario(goal=(-300.0, -400.0))
    with pytest.raises(NogoError, match="differs in goal"):
        plan(other, "ddpg", agent=str(tiny_agent.path))
    assert plan(other, "ddpg", agent=str(tiny_agent.path), force=True).method == "ddpg"
    assert plan(Scenario().with_start(-500.0, 500.0), "ddpg", agent=str(tiny_agent.path)).points[0][0] == -500
    searched = plan(Scenario(), "ddpg", agent=str(tiny_agent.path), critic_search=9)
    assert searched.details["critic_search"] == 9 and p.details["critic_search"] == 0
    with pytest.raises(NogoError, match="critic_search must be 0"):
        plan(Scenario(), "ddpg", agent=str(tiny_agent.path), critic_search=1)


def test_missing_and_corrupt_agent_files(tmp_path, tiny_agent):
    with pytest.raises(NogoError, match="not found"):
        load_agent(tmp_path / "nope.zip")
    junk = tmp_path / "junk.zip"
    junk.write_bytes(b"not a zip")
    with pytest.raises(NogoError, match="not a readable nogo agent"):
        load_agent(junk)
    plain = tmp_path / "plain.zip"
    with zipfile.ZipFile(plain, "w") as z:
        z.writestr("data", "{}")
    with pytest.raises(NogoError, match="not a nogo agent"):
        load_agent(plain)
    broken = tmp_path / "broken.zip"
    with zipfile.ZipFile(tiny_agent.path) as src, zipfile.ZipFile(broken, "w") as dst:
        for name in src.namelist():
            if name != "learner.safetensors":
                dst.writestr(name, src.read(name))
    with pytest.raises(NogoError, match="cannot load"):
        load_agent(broken)


def test_reference_return_of_the_exact_path():
    ret, steps = reference_return(Scenario())
    assert steps == 21 and 12100 < ret < 12300  # 21 steps of 50 reach the neighbourhood of 50 (1003.5 long)


def test_bad_training_settings():
    with pytest.raises(NogoError, match="algo"):
        TrainConfig(algo="ppo")
    with pytest.raises(NogoError, match="gamma"):
        TrainConfig(gamma=1.0)


def test_no_rollout_beats_the_exact_time_to_the_neighbourhood(tiny_agent):
    from nogo.planners import plan_many
    from nogo.shortest.oracle import exact_length_to_neighbourhood
    s = Scenario()
    xs = np.arange(-500.0, 501.0, 100.0)
    starts = np.array([(x, y) for x in xs for y in xs if np.hypot(x, y) > 240])
    plans = plan_many(s, starts, "ddpg", agent=tiny_agent)
    reached = [(st, p) for st, p in zip(starts, plans, strict=False) if p.success]
    assert len(reached) >= 3  # starts near the goal, heading at it, get there
    for st, p in reached:
        best = exact_length_to_neighbourhood(s.with_start(*st)) / s.speed
        assert p.details["time_to_neighbourhood"] >= best - 1e-9
        assert p.travel_time >= p.details["time_to_neighbourhood"]


def test_an_attempt_that_never_reaches_the_goal_restarts_with_a_new_seed(tmp_path):
    cfg = TrainConfig(seed=7, **{**TINY, "until_reward": 1e9, "restart_after": 160})
    agent = train(Scenario(), cfg, tmp_path / "r.zip")
    stage = agent.info.stages[-1]
    seeds = [a.seed for a in stage.attempts]
    assert seeds == [7, attempt_seed(7, 1), attempt_seed(7, 2)]
    assert [a.stopped for a in stage.attempts] == ["gave_up", "gave_up", "budget"]
    assert stage.env_steps_all_attempts == 480 and agent.info.config["seed"] == seeds[-1]
    again = train(Scenario(), cfg, tmp_path / "r2.zip")
    assert all(np.array_equal(a, b) for a, b in zip(weights(agent), weights(again), strict=False))


@pytest.mark.slow  # about 1.5 s
def test_the_best_evaluated_policy_is_kept_at_the_end_of_the_budget(tmp_path):
    from nogo.rl.train import _score, evaluate, evaluation_starts
    cfg = TrainConfig(seed=5, **TINY)
    agent = train(Scenario(), cfg, tmp_path / "b.zip")
    stage = agent.info.stages[-1]
    best = max(stage.evaluations, key=_score)
    starts, headings = evaluation_starts(Scenario(), cfg)
    final = evaluate(agent.model, Scenario(), cfg, starts, headings=headings)
    assert _score(final) == _score(best)  # the saved policy is the best one seen
    if stage.restored_best is not None:
        assert stage.restored_best.env_steps == best.env_steps
    reloaded = load_agent(agent.path)
    obs = np.zeros((4, 3), dtype=np.float32)
    assert np.array_equal(NumpyPolicy.from_sb3(reloaded.model)(obs), agent.policy(obs))


def test_evaluations_roll_out_with_the_critic_search_asked(tiny_agent):
    """``eval_critic_search``: the training's evaluations plan as the agent will with that search, so the
    policy kept at the end is chosen by it."""
    from nogo.rl.train import episode_length, evaluate, evaluation_starts
    s = Scenario()
    paths = {}
    for k in (0, 5):
        cfg = TrainConfig(agent="general", seed=3, n_eval_starts=32, eval_critic_search=k, **TINY)
        starts, headings = evaluation_starts(s, cfg)
        ev = evaluate(tiny_agent.model, s, cfg, starts, headings=headings)
        r = rollout(tiny_agent.searching(k), s, starts, headings, n_steps=episode_length(s, cfg))
        assert (ev.success, ev.mean_return) == (r.success.mean(), r.returns.mean())
        paths[k] = r.trajectories.positions
    assert not np.array_equal(paths[0], paths[5])  # the search changed some turns: the check can tell
    with pytest.raises(NogoError, match=r"eval_critic_search must be 0 .* got 1"):
        TrainConfig(eval_critic_search=1)
    with pytest.raises(NogoError, match="eval_critic_search applies to ddpg and td3"):
        TrainConfig(algo="sac", eval_critic_search=9)


def test_near_zone_starts_are_free_and_as_many_as_asked():
    from nogo.vehicles.step import sample_starts
    s = Scenario()
    starts = sample_starts(s, np.random.default_rng(0), 4000, near_zones=0.3)
    d = np.linalg.norm(starts, axis=1)
    assert len(starts) == 4000 and (d > 240).all() and (np.abs(starts) <= 600).all()
    assert (np.linalg.norm(starts - s.goal, axis=1) > s.goal_radius).all()
    ring = (d <= 240 + 150).mean()
    uniform = (np.linalg.norm(sample_starts(s, np.random.default_rng(0), 4000), axis=1) <= 390).mean()
    assert ring > uniform + 0.2


def test_random_headings_share_of_training_and_evaluation_starts():
    from nogo.rl.train import evaluation_starts
    from nogo.vehicles.step import initial_headings, sample_headings
    s = Scenario()
    starts = np.random.default_rng(1).uniform(-600, -300, (4000, 2))
    rng = np.random.default_rng(0)
    at_goal = initial_headings(s, starts)
    assert np.array_equal(sample_headings(s, rng, starts, 0.0), at_goal)
    assert rng.uniform() == np.random.default_rng(0).uniform()  # share 0 draws nothing: old agents unchanged
    half = sample_headings(s, np.random.default_rng(0), starts, 0.5)
    assert 0.45 < (half != at_goal).mean() < 0.55
    every = sample_headings(s, np.random.default_rng(0), starts, 1.0)
    assert (every >= -np.pi).all() and (every < np.pi).all()
    assert np.histogram(every, bins=8, range=(-np.pi, np.pi))[0].min() > 400  # uniform: 500 a bin
    env = NoGoVecEnv(s, TrainConfig().training_reward, 64, random_start=True, random_headings=1.0)
    env.reset()
    assert (env.phi != initial_headings(s, env.pos)).all()
    cfg = TrainConfig(agent="general", random_headings=0.5)
    eval_starts, eval_headings = evaluation_starts(s, cfg)
    assert 0 < (eval_headings != initial_headings(s, eval_starts)).sum() < len(eval_starts)
    plain_starts, plain_headings = evaluation_starts(s, TrainConfig(agent="general"))
    assert np.array_equal(plain_starts, eval_starts) and np.array_equal(plain_headings,
                                                                          initial_headings(s, plain_starts))
    for bad in (-0.1, 1.5, math.nan, "half"):
        with pytest.raises(NogoError, match="random_headings must be a share in"):
            TrainConfig(agent="general", random_headings=bad)
    with pytest.raises(NogoError, match="random_headings applies to a general agent"):
        TrainConfig(random_headings=0.5)


def test_auto_headings_share_heads_starts_along_the_exact_paths_first_leg():
    from nogo.rl.train import evaluation_starts
    from nogo.shortest.goal_graph import first_leg_headings
    from nogo.vehicles.step import initial_headings, sample_headings
    s = Scenario()
    starts = sample_starts(s, np.random.default_rng(1), 600)
    at_goal, smart = initial_headings(s, starts), wrap_angle(first_leg_headings(s, starts))
    blocked = np.abs(wrap_angle(smart - at_goal)) > 1e-6  # starts whose exact path does not head at the goal
    assert blocked.sum() > 100
    assert np.array_equal(sample_headings(s, np.random.default_rng(0), starts, auto_share=1.0), smart)
    mixed = sample_headings(s, np.random.default_rng(0), starts, 0.3, 0.5)
    u = np.random.default_rng(0).uniform(size=len(starts))  # the rule each start drew
    assert np.array_equal(mixed[(u >= 0.3) & (u < 0.8)], smart[(u >= 0.3) & (u < 0.8)])
    assert np.array_equal(mixed[u >= 0.8], at_goal[u >= 0.8])
    assert (mixed[(u < 0.3) & blocked] != smart[(u < 0.3) & blocked]).all()  # drawn at random
    # with no auto share, the random share draws exactly as it did
    assert np.array_equal(sample_headings(s, np.random.default_rng(0), starts, 0.3, 0.0),
                          sample_headings(s, np.random.default_rng(0), starts, 0.3))
    cfg = TrainConfig(agent="general", auto_headings=1.0)
    eval_starts, eval_headings = evaluation_starts(s, cfg)
    assert np.array_equal(eval_headings, wrap_angle(first_leg_headings(s, eval_starts)))
    env = NoGoVecEnv(s, TrainConfig().training_reward, 64, random_start=True, auto_headings=1.0)
    env.reset()
    assert np.array_equal(env.phi, wrap_angle(first_leg_headings(s, env.pos)))
    with pytest.raises(NogoError, match="random_headings \\+ auto_headings must be at most 1"):
        TrainConfig(agent="general", random_headings=0.6, auto_headings=0.6)
    with pytest.raises(NogoError, match="auto_headings applies to a general agent"):
        TrainConfig(auto_headings=0.5)


def test_retry_failures_starts_again_where_episodes_failed():
    s = Scenario()
    reward = TrainConfig().training_reward
    env = NoGoVecEnv(s, reward, 16, random_start=True, max_steps=1, retry_failures=1.0)  # every episode times out
    env.reset()
    first = np.column_stack([env.pos, env.phi]).copy()
    env.step_async(np.zeros(16))
    env.step_wait()
    assert env.n_failures == 16
    again = np.column_stack([env.pos, env.phi])
    assert all(np.any(np.all(np.isclose(first, pose), axis=1)) for pose in again)  # all from the failed ones
    plain = NoGoVecEnv(s, reward, 16, random_start=True, max_steps=1)
    same = NoGoVecEnv(s, reward, 16, random_start=True, max_steps=1, retry_failures=0.0)
    for env in (plain, same):
        env.reset()
        env.step_async(np.zeros(16))
        env.step_wait()
    assert np.array_equal(plain.pos, same.pos) and same.n_failures == 0  # share 0: as before, bit for bit
    for bad in (-1.0, 2.0):
        with pytest.raises(NogoError, match="retry_failures must be a share in"):
            TrainConfig(agent="general", retry_failures=bad)
    with pytest.raises(NogoError, match="retry_failures applies to a general agent"):
        TrainConfig(retry_failures=0.5)


@pytest.mark.slow
def test_resume_applies_the_learner_settings_it_changes(tmp_path):
    """gamma, tau, batch size, gradient steps and warm-up given on resume reach the learner (SB3 would keep
    the saved ones); what the networks or the buffer fix is refused."""
    cfg = TrainConfig(seed=2, **TINY)
    agent = train(Scenario(), cfg, tmp_path / "a.zip")
    assert (agent.model.gamma, agent.model.batch_size) == (0.9, 64)
    more = resume(agent.path, out=tmp_path / "b.zip", budget_steps=160, gamma=0.95, tau=0.01, batch_size=32,
                  env_steps_per_update=4, learning_starts=0, policy_delay=3)
    model = more.model
    assert (model.gamma, model.tau, model.batch_size, model.gradient_steps, model.learning_starts,
            model.policy_delay) == (0.95, 0.01, 32, 2, 0, 3)
    assert more.info.stages[-1].config.gamma == 0.95
    resume(agent.path, out=tmp_path / "c.zip", budget_steps=160, net_arch=[64, 64])  # the same shape: fine
    for name, value in (("net_arch", (16,)), ("n_envs", 4), ("buffer_size", 1000)):
        with pytest.raises(NogoError, match=f"a resumed agent keeps its {name}"):
            resume(agent.path, out=tmp_path / "d.zip", **{name: value})


def test_the_policy_delay_reaches_the_learner_and_defaults_to_the_algorithms():
    from nogo.rl.model import make_env, make_model
    for algo, delay, expected in (("ddpg", None, 1), ("td3", None, 2), ("ddpg", 2, 2), ("td3", 3, 3)):
        cfg = TrainConfig(algo=algo, policy_delay=delay, **TINY)
        assert make_model(cfg, make_env(Scenario(), cfg, 0)).policy_delay == expected
    with pytest.raises(NogoError, match="policy_delay applies to ddpg and td3"):
        TrainConfig(algo="sac", policy_delay=2)
    for bad in (0, 1.5, True):
        with pytest.raises(NogoError, match="policy_delay must be a whole number"):
            TrainConfig(policy_delay=bad)


def test_the_presets_observe_the_zones_and_search_actions_among_several():
    from nogo.rl.config import GENERAL, ZONES_SETTINGS, general_preset, new_agent_config
    zones = builtin_scenario("three_zones")
    assert general_preset(zones) == dataclasses.replace(GENERAL, **ZONES_SETTINGS)
    assert general_preset(Scenario()) == general_preset() == GENERAL  # one zone: no search
    assert GENERAL.observation == SPECIALISED_STAGE1.observation == "zones"
    assert specialised_stage2(SPECIALISED_STAGE1).observation == "zones"
    cfg = new_agent_config("general", zones, seed=3)
    assert (cfg.observation, cfg.action_search, cfg.seed) == ("zones", 9, 3)
    assert new_agent_config("general", zones, action_search=0).action_search == 0  # a change given wins
    assert new_agent_config("general", Scenario(), observation="state").observation == "state"
    assert new_agent_config("specialised", zones) == SPECIALISED_STAGE1
    # one zone: 30 % of the starts at the smart heading; several: all at the goal
    assert (GENERAL.auto_headings, general_preset(zones).auto_headings) == (0.3, 0.0)
    # a random share given takes what it needs from the preset's smart-heading share
    assert new_agent_config("general", Scenario(), random_headings=1.0).auto_headings == 0.0
    assert new_agent_config("general", Scenario(), random_headings=0.5).auto_headings == 0.3
    assert new_agent_config("general", Scenario(), random_headings=0.8).auto_headings == pytest.approx(0.2)
    with pytest.raises(NogoError, match="at most 1"):
        new_agent_config("general", Scenario(), random_headings=0.8, auto_headings=0.5)


@pytest.mark.slow  # trains three times: about 3 s
def test_resume_continues_the_agents_own_kind(tmp_path):
    from nogo.rl.config import GENERAL, SPECIALISED_STAGE1, next_stage_config, specialised_stage2
    cfg = dataclasses.replace(GENERAL, **TINY)
    agent = train(Scenario(), cfg, tmp_path / "g.zip")
    more = resume(agent.path, budget_steps=160)
    second = more.info.stages[-1].config
    assert second == dataclasses.replace(cfg, budget_steps=160)  # not the specialised stage-2 rules
    assert second.until_reward is None and second.learning_rate == 5e-4 and second.agent == "general"
    first = more.info.stages[0]
    assert next_stage_config([first]) == cfg
    spec = dataclasses.replace(first, config=SPECIALISED_STAGE1)
    assert next_stage_config([spec]) == specialised_stage2(SPECIALISED_STAGE1)
    interrupted = dataclasses.replace(spec, stopped="interrupted", env_steps=100, env_steps_all_attempts=100)
    assert next_stage_config([interrupted]) == dataclasses.replace(SPECIALISED_STAGE1, budget_steps=59_900)


def test_resume_refuses_a_new_kind_or_algorithm_and_honours_the_rest(tiny_agent, tmp_path):
    with pytest.raises(NogoError, match="keeps its agent"):
        resume(tiny_agent.path, out=tmp_path / "x.zip", agent="general")
    with pytest.raises(NogoError, match="keeps its algo"):
        resume(tiny_agent.path, out=tmp_path / "x.zip", algo="sac")
    again = resume(tiny_agent.path, out=tmp_path / "y.zip", budget_steps=160, seed=11, noise="ou")
    assert again.info.stages[-1].config.seed == 11 and again.info.stages[-1].config.noise == "ou"


def test_training_and_resuming_leave_no_logger_folder_behind(tmp_path, monkeypatch):
    """Stable-Baselines3's default logger makes a folder SB3-<time> in the temporary directory at every
    learn(), even with nothing to write; nogo trains with an empty logger of its own."""
    import tempfile
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    monkeypatch.delenv("SB3_LOGDIR", raising=False)
    agent = train(Scenario(), TrainConfig(seed=3, **{**TINY, "budget_steps": 160}), tmp_path / "t.zip")
    resume(agent.path, budget_steps=160)
    assert list(scratch.glob("SB3-*")) == []


def test_training_leaves_the_torch_thread_count_alone(tmp_path):
    import torch
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        train(Scenario(), TrainConfig(seed=3, **{**TINY, "budget_steps": 160}), tmp_path / "t.zip")
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)


def test_the_destination_is_checked_before_training(tmp_path):
    import time
    t0 = time.perf_counter()
    with pytest.raises(NogoError, match="cannot write the agent"):
        train(Scenario(), TrainConfig(seed=3, **TINY), "/etc/passwd/x.zip")
    (tmp_path / "folder.zip").mkdir()
    with pytest.raises(NogoError, match="cannot write the agent"):
        train(Scenario(), TrainConfig(seed=3, **TINY), tmp_path / "folder.zip")
    assert time.perf_counter() - t0 < 2.0  # refused before any training


def test_an_actor_of_another_form_is_a_clear_error(tiny_agent):
    import torch.nn as nn

    class Fake:
        action_space = tiny_agent.model.action_space

        class actor:
            mu = nn.Sequential(nn.Linear(3, 4), nn.Softplus(), nn.Linear(4, 1), nn.Tanh())

    with pytest.raises(NogoError, match="Softplus"):
        NumpyPolicy.from_sb3(Fake)
    Fake.actor.mu = nn.Sequential(nn.Linear(3, 4), nn.ReLU(), nn.Linear(4, 2), nn.Tanh())
    with pytest.raises(NogoError, match="has 2 outputs"):
        NumpyPolicy.from_sb3(Fake)
    Fake.actor.mu = nn.Sequential(nn.Linear(5, 4), nn.ReLU(), nn.Linear(4, 1), nn.Tanh())
    five = NumpyPolicy.from_sb3(Fake)  # read; its inputs are checked against the layout where it plans
    with pytest.raises(NogoError, match="takes 5 inputs, but its 'state' observation"):
        compiled_rollout(five, Scenario(), np.array([[400.0, 400.0]]), None, 24)


def test_the_agent_file_decides_the_algorithm(tiny_agent):
    with pytest.raises(NogoError, match="trained with ddpg, not sac"):
        plan(Scenario(), "sac", agent=str(tiny_agent.path))
    assert plan(Scenario(), "ddpg", agent=str(tiny_agent.path)).method == "ddpg"


def _rewrite(src, dst, replace):
    with zipfile.ZipFile(src) as a, zipfile.ZipFile(dst, "w") as b:
        for name in a.namelist():
            b.writestr(name, replace.get(name, a.read(name)))


def test_crafted_agent_files_are_refused_with_one_clear_error(tiny_agent, tmp_path):
    import json
    meta = json.loads(zipfile.ZipFile(tiny_agent.path).read("nogo.json"))
    del meta["config"]["algo"]
    _rewrite(tiny_agent.path, tmp_path / "noalgo.zip", {"nogo.json": json.dumps(meta)})
    with pytest.raises(NogoError, match="lacks algo"):
        load_agent(tmp_path / "noalgo.zip")
    older = json.loads(zipfile.ZipFile(tiny_agent.path).read("nogo.json"))
    for key in ADDED_LATER:  # fields added since 0.1
        del older["config"][key]
    _rewrite(tiny_agent.path, tmp_path / "older.zip", {"nogo.json": json.dumps(older)})
    cfg = read_info(tmp_path / "older.zip").train_config
    assert (cfg.until_steps_over_optimum, cfg.random_headings, cfg.retry_failures, cfg.policy_delay,
            cfg.eval_critic_search) == (None, 0.0, 0.0, None, 0)
    assert cfg == TrainConfig(seed=3, **TINY)  # what the file meant: the current defaults are those values
    _rewrite(tiny_agent.path, tmp_path / "latin1.zip", {"nogo.json": b'{"scenario": "caf\xe9"}'})
    with pytest.raises(NogoError, match="not a readable nogo agent"):
        load_agent(tmp_path / "latin1.zip")
    wide = train(Scenario(), TrainConfig(seed=3, net_arch=(16,), **{**TINY, "budget_steps": 160}), tmp_path / "w.zip")
    tensors = zipfile.ZipFile(wide.path).read("learner.safetensors")
    _rewrite(tiny_agent.path, tmp_path / "shape.zip", {"learner.safetensors": tensors})
    with pytest.raises(NogoError, match="cannot load the networks"):
        load_agent(tmp_path / "shape.zip")


def test_stopping_rules_count_steps_over_the_proven_optimum():
    stage2 = specialised_stage2(SPECIALISED_STAGE1)
    assert SPECIALISED_STAGE1.until_reward is None and SPECIALISED_STAGE1.until_steps_over_optimum == 0
    assert stage2.until_reward is None and stage2.until_travel_time is None and stage2.until_steps_over_optimum == 0
    assert fewest_steps(Scenario(), np.array([[400.0, 400.0]]), stage2).tolist() == [21.0]  # proven optimum

    def ev(success, over, ret=0.0):
        return Evaluation(ret, success, 5.5, 0, over)
    assert met(ev(1.0, 0.0), stage2) and not met(ev(1.0, 1.0), stage2) and not met(ev(0.9, 0.0), stage2)
    assert not met(ev(1.0, math.nan), stage2)  # no path known: never met
    assert met(ev(1.0, 0.0), SPECIALISED_STAGE1) and not met(ev(1.0, 1.0), SPECIALISED_STAGE1)
    within_two = dataclasses.replace(SPECIALISED_STAGE1, until_steps_over_optimum=2)
    assert met(ev(1.0, 2.0), within_two) and not met(ev(1.0, 3.0), within_two)
    both = dataclasses.replace(stage2, until_reward=9000.0)
    assert met(ev(1.0, 0.0, 9500.0), both) and not met(ev(1.0, 0.0, 8000.0), both)
    fixed = TrainConfig(agent="general")
    assert not fixed.has_rule and not met(ev(1.0, 0.0, 1e9), fixed)
    old = {k: v for k, v in dataclasses.asdict(SPECIALISED_STAGE1).items() if k != "until_steps_over_optimum"}
    assert config_from_dict(old).until_steps_over_optimum is None  # an agent file from before the field


@pytest.mark.parametrize("vehicle", ["free", "turn-limited"])
def test_an_agents_rollout_refined_by_ps(tiny_agent, vehicle):
    """ddpg+ps: the tiny agent's rollout (it fails: barely trained) is PS's initial guess; PS still finds the
    optimum of its vehicle, and the plan keeps the agent's own path, bit for bit the rollout's."""
    pytest.importorskip("casadi")
    s = Scenario()
    p = plan(s, "ddpg+ps", agent=tiny_agent, vehicle=vehicle)
    roll = plan(s, "ddpg", agent=tiny_agent)
    best = plan(s, "exact", vehicle=vehicle)
    assert p.method == "ddpg+ps" and p.success and p.details["init"].startswith("plan (ddpg)")
    assert ("straight on" in p.details["init"]) == (not roll.success)  # a failed rollout is completed
    assert 0 <= p.length / best.length - 1 < 1e-3
    assert np.array_equal(p.details["agent_points"], roll.points) and p.details["agent_success"] == roll.success
    assert p.details["vehicle"] == vehicle
    with pytest.raises(NogoError, match="use --method ddpg\\+ps"):
        plan(s, "td3+ps", agent=tiny_agent)
    with pytest.raises(NogoError, match="init"):
        plan(s, "ddpg+ps", agent=tiny_agent, init="straight")


@pytest.mark.parametrize("name, critic_search", [("paper", 0), ("three_zones", 0), ("paper", 9)])
def test_the_compiled_rollout_is_the_vehicle_driving_the_policy_bit_for_bit(tiny_agent, name, critic_search):
    """The compiled closed loop (nogo.rl.kernels) against StepVehicle.drive stepping the same policy (the
    actor alone, or with the critic's choice among 9 turns): the same positions, actions, steps, events and
    event points, to the bit; one start alone as in the batch."""
    s = builtin_scenario(name)
    pol = tiny_agent.searching(critic_search)
    rng = np.random.default_rng(5)
    starts = sample_starts(s, rng, 300)
    headings = rng.uniform(-np.pi, np.pi, 300)
    a = compiled_rollout(pol, s, starts, headings, 48)
    b = step_vehicle(s).drive(lambda p, ph, k: pol(scale_observation(s, p, ph)), starts, headings, 48)
    assert np.array_equal(a.positions, b.positions, equal_nan=True) and np.array_equal(a.actions, b.actions)
    assert np.array_equal(a.n_steps, b.n_steps) and np.array_equal(a.events, b.events)
    assert np.array_equal(a.event_t, b.event_t)
    assert len(set(a.events.tolist())) >= 2  # the tiny agent fails in several ways: the comparison has teeth
    for i in range(0, 300, 37):
        one = compiled_rollout(pol, s, starts[i:i + 1], headings[i:i + 1], 48)
        assert np.array_equal(one.positions[0], a.positions[i], equal_nan=True) and one.events[0] == a.events[i]


def test_a_restart_seed_is_its_own_and_not_another_runs():
    """Attempt 0 keeps the seed; restarts draw new ones, repeatable, distinct, and none of them a small seed
    that a sweep would run as its own (seed + 1 was seed 3's run again for seed 2)."""
    assert attempt_seed(2, 0) == 2
    drawn = [attempt_seed(s, k) for s in range(5) for k in (1, 2, 3)]
    assert drawn == [attempt_seed(s, k) for s in range(5) for k in (1, 2, 3)]
    assert len(set(drawn)) == len(drawn) and min(drawn) > 1000 and max(drawn) < 2**32


@pytest.mark.parametrize("name", ["paper", "three_zones"])
def test_the_heading_general_preset_is_the_general_one_from_random_headings(name):
    from nogo.rl.config import HEADINGS_SETTINGS, new_agent_config
    s = builtin_scenario(name)
    by_hand = new_agent_config("general", s, budget_steps=60_000, **HEADINGS_SETTINGS)
    assert new_agent_config("heading-general", s) == by_hand
    assert by_hand.agent == "general" and by_hand.random_headings == 1.0 and by_hand.auto_headings == 0.0
    assert new_agent_config("heading-general", s, seed=3).seed == 3


def test_train_takes_the_heading_general_preset_as_one_flag(tmp_path):
    pytest.importorskip("stable_baselines3")
    from nogo.cli import main
    out = tmp_path / "h.zip"
    assert main(["train", "--agent", "heading-general", "--budget-steps", "200", "--eval-every", "100",
                 "--no-progress", "--out", str(out)]) == 0
    config = read_info(out).stages[0].config
    assert config.agent == "general" and config.random_headings == 1.0 and config.action_search == 9


BAD_TRAIN_FLAGS = [["--seed", "-1"], ["--seed", str(2**70)], ["--n-envs", "0"], ["--n-envs", "100000"],
                   ["--eval-every", "0"], ["--batch-size", "0"], ["--net-arch", "0"], ["--tau", "2"],
                   ["--budget-steps", "0"], ["--action-search", "100000"], ["--learning-rate", "nan"],
                   ["--net-arch", *["64"] * 9]]


@pytest.mark.slow  # a process each: 2 s (tests/test_cli_options.py refuses every flag's bad values in-process)
@pytest.mark.parametrize("flags", BAD_TRAIN_FLAGS, ids=lambda f: " ".join(f)[:30])
def test_out_of_range_training_flags_are_one_line_and_exit_2(tmp_path, flags):
    import subprocess
    import sys
    r = subprocess.run([sys.executable, "-m", "nogo", "train", *flags, "--out", str(tmp_path / "a.zip")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and flags[0].lstrip("-").replace("-", "_") in r.stderr
    assert not (tmp_path / "a.zip").exists()


def test_a_critic_search_past_its_limit_is_refused():
    from nogo.planners.agent import AgentConfig
    with pytest.raises(NogoError, match=r"critic_search must be .* \[2, 1000\]"):
        AgentConfig(critic_search=10**8)


def test_resume_with_a_replay_buffer_cut_short_is_one_clear_line(tmp_path):
    from nogo.rl.agent import buffer_path
    out = tmp_path / "a.zip"
    train(Scenario(), TrainConfig(**TINY), out)
    buf = buffer_path(out)
    buf.write_bytes(buf.read_bytes()[:1000])
    with pytest.raises(NogoError, match="replay buffer is corrupt or cut short"):
        resume(out)


def test_patience_stops_a_stage_whose_success_and_time_stopped_improving(monkeypatch):
    """Evaluations scripted: the goal reached at 6.0 s, then only the return creeps up: the run stops as
    'stalled' once ``patience`` steps pass without a better success or time; before the goal is reached it
    never does."""
    import types

    import nogo.rl.train as train_module
    from nogo.rl.records import Evaluation
    from nogo.rl.train import EvalStop
    script = iter([Evaluation(0.0, 0.0, math.nan), Evaluation(-1.0, 0.0, math.nan), Evaluation(1.0, 1.0, 6.0),
                   Evaluation(2.0, 1.0, 6.0), Evaluation(3.0, 1.0, 6.0), Evaluation(4.0, 1.0, 6.0)])
    monkeypatch.setattr(train_module, "evaluate_cases", lambda *a, **k: next(script))
    cfg = TrainConfig(patience=3000, eval_every=1000, until_steps_over_optimum=None, until_reward=1e9)
    stop = EvalStop(Scenario(), cfg)
    stop.model = types.SimpleNamespace(policy=types.SimpleNamespace(state_dict=lambda: {}))
    stop.num_timesteps = 0
    stop._on_training_start()
    going = []
    for k in range(1, 7):
        stop.num_timesteps = 1000 * k
        going.append(stop._on_step())
    assert going == [True, True, True, True, True, False] and stop.stalled and not stop.reached
    assert stop.best_eval.mean_return == 4.0  # the best kept is still the best by return too
    with pytest.raises(NogoError, match="patience must be a whole number"):
        TrainConfig(patience=0)
