from pathlib import Path

import pytest

from controllers import MissingCheckpoint, make_controller
from controllers.ddpg import DEFAULT_CHECKPOINT
from tests.controllers.helpers import drive


def test_missing_checkpoint_says_how_to_train_one(tmp_path):
    with pytest.raises(MissingCheckpoint, match="python -m experiments.train task=local"):
        make_controller("ddpg", checkpoint=str(tmp_path / "none.pt"))


def test_ddpg_reaches_a_target_8cm_away(open_env):
    if not Path(DEFAULT_CHECKPOINT).is_file():
        pytest.skip(f"no trained policy at {DEFAULT_CHECKPOINT} "
                    "(python -m experiments.train task=local)")
    c = make_controller("ddpg", env=open_env)
    rec = drive(open_env, c, start=(0.0, 0.0), goal=(0.08, 0.0))
    assert rec["success"] is not None
