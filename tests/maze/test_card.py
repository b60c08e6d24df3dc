"""Task cards (maze/card.py): read off the envs, and docs/envs.md holds them as they are."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym

import maze  # noqa: F401  (registers the env ids)
from maze.card import ENV_IDS, cards_in, task_card, updated

PAGE = Path(__file__).resolve().parents[2] / "docs" / "envs.md"


def test_every_env_id_has_a_card_that_matches_the_env():
    registered = sorted(k for k in gym.registry if k.startswith("Labyrinth"))
    assert sorted(ENV_IDS) == registered
    cards = cards_in(PAGE.read_text(encoding="utf-8"))
    assert sorted(cards) == registered
    for env_id in ENV_IDS:
        assert cards[env_id] == task_card(env_id), (
            f"the card of {env_id} in docs/envs.md is out of date: python -m maze.card "
            f"--update docs/envs.md")


def test_a_card_says_what_its_env_does():
    card = task_card("LabyrinthPixels-v0")
    assert "(64, 64, 6) uint8" in card and "LabyrinthPixelsEnv" in card
    dense = task_card("LabyrinthDense-v0")
    assert "geodesic" in dense and "`reward_type='dense'`" in dense
    env = gym.make("Labyrinth-v0", maze="classic")
    lay = env.unwrapped.obs_layout
    env.close()
    s = lay.slice("tilts")
    assert f"`[{s.start}:{s.stop}]` board tilt" in task_card("Labyrinth-v0")
    stale = "<!-- card: Labyrinth-v0 -->\n| old |\n<!-- /card -->\n"
    assert cards_in(updated(stale))["Labyrinth-v0"] == task_card("Labyrinth-v0")
