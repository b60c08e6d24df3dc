import numpy as np

from controllers import make_controller
from controllers.base import Physics
from controllers.dynamics import SamplePlan, load_or_collect
from controllers.mpc import identify, lqr_gain
from tests.controllers.helpers import N_COMMANDS, drive


def test_identified_model_is_a_rolling_ball_behind_a_lagging_actuator():
    model = identify(load_or_collect(Physics.default("steel"), SamplePlan(n_commands=N_COMMANDS)))
    A, B = model.A, model.B[:, 0]
    np.testing.assert_allclose(A[0, 1], 0.01, rtol=0.05)  # p' = p + v dt
    np.testing.assert_allclose(model.acc_per_rad, 5 / 7 * 9.81, rtol=0.15)
    assert 0.0 < A[2, 2] < 1.0 and B[2] > 0  # the tilt follows the command with a lag
    np.testing.assert_allclose(B[2] / (1 - A[2, 2]), 1.0, atol=0.15)  # and reaches it
    K = lqr_gain(model, (1.0, 0.05, 0.0), 0.05)
    closed = A - model.B @ K
    assert np.abs(np.linalg.eigvals(closed)).max() < 1.0


def test_mpc_reaches_a_target_8cm_away_and_arrives_slowly(open_env):
    mpc = make_controller("mpc", env=open_env, n_commands=N_COMMANDS)
    rec = drive(open_env, mpc, start=(0.0, -0.03), goal=(0.08, -0.03), stop_on_success=False)
    assert rec["success"] is not None
    assert rec["distance"][-50:].max() < 0.005
    assert rec["hits"] == 0
    # Arrives slower than the direction-vector controller, which does not brake.
    naive = drive(open_env, make_controller("direction", env=open_env), start=(0.0, -0.03),
                  goal=(0.08, -0.03))
    assert rec["speed"][rec["success"] - 1] < 0.5 * naive["speed"][naive["success"] - 1]
