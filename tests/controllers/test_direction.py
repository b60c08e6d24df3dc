import numpy as np

from controllers import make_controller
from tests.controllers.helpers import drive


def test_direction_reaches_a_target_8cm_away(open_env):
    c = make_controller("direction", env=open_env)
    rec = drive(open_env, c, start=(0.0, 0.0), goal=(0.08, 0.0))
    assert rec["success"] is not None


def test_direction_command_is_accumulated_and_limited(open_env):
    c = make_controller("direction", env=open_env, gain=10.0, leak=1.0, limit_deg=2.0)
    obs, _ = open_env.reset(seed=0, options={"start": (0.0, 0.0), "goal": (0.08, 0.0)})
    c.reset(obs)
    first = c.act(obs, (0.08, 0.0))
    second = c.act(obs, (0.08, 0.0))  # same error again: the command grows
    assert second[0] > first[0] > 0 and abs(first[1]) < 1e-6
    for _ in range(20):
        a = c.act(obs, (0.08, 0.0))
    # 2 degrees of a 5 degree full scale
    np.testing.assert_allclose(a[0], 2.0 / 5.0, rtol=1e-5)
