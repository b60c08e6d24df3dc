"""Tests of rl/ddpg.py: Polyak averaging, targets, acting, checkpoints."""

import numpy as np
import pytest
import torch

from rl.ddpg import DDPG, CheckpointError, polyak_update
from rl.replay import Batch

OBS, GOAL, ACT = 3, 2, 2


def make_agent(seed: int = 0, obs_dim: int = OBS, hidden=(16, 16), **kwargs) -> DDPG:
    return DDPG(obs_dim, GOAL, ACT, hidden_sizes=hidden, rng=np.random.default_rng(seed), **kwargs)


def random_batch(rng: np.random.Generator, size: int = 32, obs_dim: int = OBS) -> Batch:
    return Batch(
        obs=rng.normal(size=(size, obs_dim)).astype(np.float32),
        goal=rng.normal(size=(size, GOAL)).astype(np.float32),
        action=rng.uniform(-1, 1, size=(size, ACT)).astype(np.float32),
        reward=-(rng.random(size) < 0.7).astype(np.float32),
        next_obs=rng.normal(size=(size, obs_dim)).astype(np.float32),
        done=(rng.random(size) < 0.1).astype(np.float32),
        relabelled=np.zeros(size, bool),
        episode=np.zeros(size, int),
        t=np.zeros(size, int),
    )


def test_polyak_update_matches_its_formula():
    params = [torch.tensor([1.0, 2.0]), torch.tensor([[-4.0]])]
    targets = [torch.tensor([3.0, 5.0]), torch.tensor([[8.0]])]
    polyak_update(params, targets, tau=0.25)
    torch.testing.assert_close(targets[0], torch.tensor([2.5, 4.25]))  # 0.25 p + 0.75 t
    torch.testing.assert_close(targets[1], torch.tensor([[5.0]]))
    torch.testing.assert_close(params[0], torch.tensor([1.0, 2.0]))  # sources untouched
    polyak_update(params, targets, tau=1.0)
    torch.testing.assert_close(targets[1], torch.tensor([[-4.0]]))


def test_polyak_update_works_on_parameters_that_require_grad():
    net, target = torch.nn.Linear(2, 1), torch.nn.Linear(2, 1)
    expected = [0.1 * p.detach() + 0.9 * t.detach() for p, t in
                zip(net.parameters(), target.parameters(), strict=True)]
    polyak_update(net.parameters(), target.parameters(), 0.1)
    for value, want in zip(target.parameters(), expected, strict=True):
        torch.testing.assert_close(value.detach(), want)


def test_targets_start_equal_and_move_by_tau():
    agent = make_agent(tau=0.5)
    for p, t in zip(agent.actor.parameters(), agent.actor_target.parameters(), strict=True):
        torch.testing.assert_close(p, t)
    agent.update(random_batch(np.random.default_rng(0)))
    before = [t.clone() for t in agent.critic_target.parameters()]
    agent.update_targets()
    for p, t, old in zip(agent.critic.parameters(), agent.critic_target.parameters(), before,
                         strict=True):
        torch.testing.assert_close(t, 0.5 * p.detach() + 0.5 * old)


@pytest.mark.parametrize(("bias", "expected"), [(100.0, 0.0), (-1000.0, -1.0 / (1.0 - 0.9))])
def test_td_target_is_clipped_to_the_return_range(bias, expected):
    agent = make_agent(gamma=0.9)
    with torch.no_grad():
        agent.critic_target.net[-1].weight.zero_()
        agent.critic_target.net[-1].bias.fill_(bias)
    batch = random_batch(np.random.default_rng(0))
    batch = Batch(**{**batch.__dict__, "reward": np.full(32, -1, np.float32),
                     "done": np.zeros(32, np.float32)})
    torch.testing.assert_close(agent.td_target(batch), torch.full((32,), expected))
    unclipped = make_agent(gamma=0.9, clip_target=False)
    unclipped.critic_target.load_state_dict(agent.critic_target.state_dict())
    unclipped.actor_target.load_state_dict(agent.actor_target.state_dict())
    torch.testing.assert_close(unclipped.td_target(batch), torch.full((32,), -1 + 0.9 * bias))


def test_done_stops_bootstrapping():
    agent = make_agent(gamma=0.9)
    batch = random_batch(np.random.default_rng(0))
    batch = Batch(**{**batch.__dict__, "done": np.ones(32, np.float32)})
    torch.testing.assert_close(agent.td_target(batch), torch.as_tensor(batch.reward))


def test_act_single_and_batched():
    agent = make_agent(random_eps=0.0, noise_std=0.0)
    rng = np.random.default_rng(0)
    obs, goal = rng.normal(size=(5, OBS)), rng.normal(size=(5, GOAL))
    batched = agent.act(obs, goal, deterministic=True)
    assert batched.shape == (5, ACT) and batched.dtype == np.float32
    single = agent.act(obs[2], goal[2], deterministic=True)
    assert single.shape == (ACT,)
    np.testing.assert_allclose(single, batched[2], rtol=1e-6)
    np.testing.assert_allclose(agent.act(obs, goal), batched, rtol=1e-6)  # no noise configured
    assert np.abs(batched).max() <= 1.0


def test_exploration_noise_and_random_actions():
    agent = make_agent(noise_std=0.3, random_eps=0.0)
    obs, goal = np.zeros((2000, OBS)), np.zeros((2000, GOAL))
    mean_action = agent.act(obs[:1], goal[:1], deterministic=True)
    noisy = agent.act(obs, goal)
    assert np.abs(noisy).max() <= 1.0
    assert 0.2 < (noisy - mean_action).std() < 0.35
    uniform = make_agent(random_eps=1.0).act(obs, goal)
    assert uniform.min() < -0.95 and uniform.max() > 0.95  # uniform over [-1, 1]
    np.testing.assert_allclose(uniform.mean(), 0.0, atol=0.05)


def test_nan_inputs_are_refused():
    agent = make_agent()
    with pytest.raises(ValueError, match="observation contains NaN"):
        agent.act(np.array([0.0, np.nan, 1.0]), np.zeros(GOAL))
    with pytest.raises(ValueError, match="goal contains NaN"):
        agent.act(np.zeros((4, OBS)), np.full((4, GOAL), np.inf))
    with pytest.raises(ValueError, match="obs_dim=3"):
        agent.act(np.zeros(OBS + 1), np.zeros(GOAL))
    batch = random_batch(np.random.default_rng(0))
    batch.action[3, 1] = np.nan
    with pytest.raises(ValueError, match="'action'"):
        agent.update(batch)
    assert agent.n_updates == 0


def test_checkpoint_round_trip_continues_with_identical_losses(tmp_path):
    data_rng = np.random.default_rng(7)
    batches = [random_batch(data_rng) for _ in range(10)]
    agent = make_agent(seed=0)
    agent.update_normalizers(np.concatenate([b.obs for b in batches]),
                             np.concatenate([b.goal for b in batches]))
    for batch in batches[:4]:
        agent.update(batch)
        agent.update_targets()
    path = tmp_path / "agent.pt"
    agent.save(path, extra={"epoch": 3})
    restored = make_agent(seed=99)  # different initial weights and noise stream
    assert restored.load(path) == {"epoch": 3}
    assert restored.n_updates == 4
    for batch in batches[4:]:
        a, b = agent.update(batch), restored.update(batch)
        assert a == b
        agent.update_targets()
        restored.update_targets()
    obs, goal = batches[0].obs, batches[0].goal
    np.testing.assert_array_equal(agent.act(obs, goal), restored.act(obs, goal))  # same noise
    assert agent.torch_generator.initial_seed() == restored.torch_generator.initial_seed()
    rebuilt = DDPG.from_checkpoint(path)
    assert rebuilt.config() == make_agent().config()


def test_corrupt_checkpoint_is_refused(tmp_path):
    path = tmp_path / "x.pt"
    path.write_bytes(np.random.default_rng(0).bytes(1000))
    with pytest.raises(CheckpointError, match=r"checkpoint .*x\.pt: not a readable checkpoint"):
        make_agent().load(path)
    other = tmp_path / "other.pt"
    torch.save({"weights": torch.zeros(3)}, other)
    with pytest.raises(CheckpointError, match=r"other\.pt: not a labyrinth-ddpg checkpoint"):
        make_agent().load(other)
    with pytest.raises(FileNotFoundError, match="missing.pt"):
        make_agent().load(tmp_path / "missing.pt")


def test_mismatched_checkpoint_is_refused(tmp_path):
    path = tmp_path / "x.pt"
    make_agent(obs_dim=10).save(path)
    with pytest.raises(CheckpointError) as err:
        make_agent(obs_dim=12).load(path)
    assert str(err.value) == f"checkpoint {path}: obs_dim 10 does not match the agent's 12"
    wider = r"x\.pt: hidden_sizes \(16, 16\) does not match the agent's \(32, 16\)"
    with pytest.raises(CheckpointError, match=wider):
        make_agent(obs_dim=10, hidden=(32, 16)).load(path)
    assert issubclass(CheckpointError, ValueError)


def test_the_q_filter_drops_the_bc_term_where_the_critic_prefers_the_policy():
    agent = make_agent(bc_weight=1.0, q_filter=True)
    rng = np.random.default_rng(1)
    obs = torch.as_tensor(rng.normal(size=(64, OBS)), dtype=torch.float32)
    goal = torch.as_tensor(rng.normal(size=(64, GOAL)), dtype=torch.float32)
    demo = torch.as_tensor(rng.uniform(-1, 1, size=(64, ACT)), dtype=torch.float32)
    pi = agent.actor(obs, goal)
    with torch.no_grad():
        better = agent.critic(obs, goal, demo) > agent.critic(obs, goal, pi)
    assert 0 < int(better.sum()) < 64  # both cases occur
    loss, mask = agent.bc_loss(obs, goal, demo)
    np.testing.assert_array_equal(mask.numpy().astype(bool), better.numpy())
    sq = (pi - demo).pow(2).sum(dim=1).detach()
    assert loss.item() == pytest.approx(float((sq * better).sum() / 64), rel=1e-5)
    # the rows the filter drops give the actor no gradient from the BC term
    obs_g = obs.clone().requires_grad_(True)
    loss, mask = agent.bc_loss(obs_g, goal, demo)
    loss.backward()
    dropped = ~mask.bool()
    assert obs_g.grad[dropped].abs().max() == 0 and obs_g.grad[~dropped].abs().max() > 0
    plain = make_agent(bc_weight=1.0, q_filter=False)
    _, all_rows = plain.bc_loss(obs, goal, demo)
    assert all_rows.min() == 1


def test_a_demonstration_batch_pulls_the_actor_towards_the_teacher():
    rng = np.random.default_rng(0)
    demo = random_batch(rng, 64)
    demo = Batch(**{**demo.__dict__, "action": np.full((64, ACT), 0.8, np.float32)})
    agent = make_agent(bc_weight=10.0, q_filter=False, action_l2=0.0)
    obs, goal = agent._inputs(demo.obs, demo.goal)
    before = (agent.actor(obs, goal) - 0.8).pow(2).mean().item()
    for _ in range(50):
        out = agent.update(random_batch(rng), demo)
    after = (agent.actor(obs, goal) - 0.8).pow(2).mean().item()
    assert after < 0.2 * before and out["q_filter"] == 1.0 and out["bc"] > 0
    with pytest.raises(ValueError, match="bc_weight"):
        make_agent(bc_weight=-1.0)
