"""csot-eval on the external suites: agents that fit the native action space run; others are refused, saying why."""

import pytest

from csot_bench.eval.config import EvalConfig
from csot_bench.eval.selection import select_episodes
from csot_bench.eval.worker import EpisodeRunner


def test_external_lists_are_selected_by_name_and_not_by_all():
    refs = select_episodes("metaworld-scene", "test", episodes=1)
    assert {r.suite for r in refs} == {"metaworld-scene"} and {r.level for r in refs} == {1, 2, 3}
    assert not any(r.suite.endswith("-scene") and r.suite != "scene" for r in select_episodes("all", "train", 1))


def test_random_agent_plays_a_fetch_episode_with_native_actions(tmp_path):
    cfg = EvalConfig(agent="random", suite="fetch-scene", split="train", episodes=1, out=str(tmp_path))
    runner = EpisodeRunner(cfg)
    record = runner.run(select_episodes("fetch-scene", "train", episodes=1)[0])
    runner.close()
    assert record["error"] is None and record["steps"] > 0 and runner.agent.action_size == 4


def test_a_7d_agent_is_refused_on_a_4d_suite(tmp_path):
    cfg = EvalConfig(agent="scripted", suite="fetch-scene", split="train", episodes=1, out=str(tmp_path))
    runner = EpisodeRunner(cfg)
    with pytest.raises(ValueError, match="acts in 7-D but fetch-scene .* native 4-D"):
        runner._env_for(select_episodes("fetch-scene", "train", episodes=1)[0])
    runner.close()
