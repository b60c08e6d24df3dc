import numpy as np
import pytest

from controllers import available, make_controller
from controllers.base import Physics, read_state


def test_read_state_is_exact_for_constant_acceleration():
    dt, a, v0, p0 = 0.01, np.array([0.3, -0.2]), np.array([0.1, 0.05]), np.array([0.01, 0.02])
    t = np.arange(4)[:, None] * dt
    pos = p0 + v0 * t + 0.5 * a * t**2
    obs = np.concatenate([pos.ravel(), np.zeros(8)])
    s = read_state(obs, dt)
    np.testing.assert_allclose(s.vel, v0 + a * 3 * dt, atol=1e-12)
    np.testing.assert_allclose(s.acc, a, atol=1e-9)
    np.testing.assert_allclose(s.pos, pos[-1])


def test_read_state_refuses_a_short_vector():
    with pytest.raises(ValueError, match="expected at least 16"):
        read_state(np.zeros(10), 0.01)


def test_unknown_controller_lists_the_known_ones():
    with pytest.raises(ValueError, match="unknown controller 'lqg'") as err:
        make_controller("lqg")
    for name in available():
        assert name in str(err.value)


def test_unknown_parameters_are_named():
    with pytest.raises(ValueError, match="gian, lek") as err:
        make_controller("direction", gian=1.0, lek=0.5)
    assert "gain" in str(err.value)  # the known ones are listed
    with pytest.raises(ValueError, match="horizon"):  # knn's own param is not pid's
        make_controller("pid", horizon=0.3)


def test_physics_key_follows_the_physics():
    steel, glass = Physics.default("steel"), Physics.default("glass")
    assert steel.key() == Physics.default("steel").key()
    assert steel.key() != glass.key()
    assert steel.key() != Physics.default("steel", actuator="direct").key()
    assert steel.key() != Physics.default("steel", substeps=8).key()
    # The action scale is not physics: it does not change what the board does.
    assert steel.key() == Physics.default("steel", max_tilt=0.1).key()


@pytest.mark.parametrize("ball", ["steel", "glass"])
def test_default_physics_is_the_default_envs(ball):
    import gymnasium as gym

    import maze  # noqa: F401  (registers the env ids)

    env = gym.make("Labyrinth-v0", ball=ball)
    try:
        assert Physics.default(ball) == Physics.of_env(env)
    finally:
        env.close()


def test_default_physics_follows_the_boards_pid_gains():
    from maze.board import Board

    assert Physics.default().pid_gains == tuple(Board.DEFAULT_PID_GAINS)
    with pytest.raises(ValueError, match="unknown ball preset 'lead'"):
        Physics.default("lead")


@pytest.mark.parametrize(("name", "params", "named"), [
    ("direction", {"gain": float("nan")}, "controller 'direction': gain=nan must be a finite"),
    ("direction", {"gain": "abc"}, "gain='abc' must be a finite number"),
    ("mpc", {"q_pos": float("inf")}, "q_pos=inf must be a finite number"),
    ("knn", {"k": 2.5}, "k=2.5 must be an integer"),
])
def test_parameters_of_the_wrong_kind_are_named(name, params, named):
    with pytest.raises(ValueError, match=named):
        make_controller(name, **params)
