"""Fixed evaluation lists of the external suites: checksummed, rebuildable, what csot-eval needs."""

import json
import os

import gymnasium as gym
import pytest

import csot_bench  # noqa: F401
from csot_bench.episodes.store import ListStore
from csot_bench.external import eval_support, lists
from csot_bench.external.episode import ExternalEpisode


def test_every_list_loads_with_its_checksum():
    for suite, split, level in lists.all_lists():
        episodes = lists.load_list(suite, split, level)
        assert len(episodes) > 0 and lists.list_checksum(suite, split, level) == lists.checksum(episodes)
        assert all(e.suite == suite and e.split == split for e in episodes)
        assert {e.level for e in episodes} == {level}
        for e in episodes:
            assert e.task and e.instruction and e.max_steps > 0 and isinstance(e.seed, int)


def test_a_changed_list_is_refused(tmp_path, monkeypatch):
    src = os.path.join(lists.LIST_DIR, "fetch-scene_train.json")
    data = json.load(open(src))
    data[0]["native_seed"] += 1
    for name in os.listdir(lists.LIST_DIR):
        (tmp_path / name).write_text(open(os.path.join(lists.LIST_DIR, name)).read())
    (tmp_path / "fetch-scene_train.json").write_text(json.dumps(data))
    monkeypatch.setattr(lists, "STORE", ListStore(str(tmp_path), ExternalEpisode.from_dict, "test lists"))
    with pytest.raises(ValueError, match="checksum"):
        lists.load_list("fetch-scene", "train")


@pytest.mark.parametrize("suite", lists.EXTERNAL_SUITES)
def test_listed_episodes_rebuild_exactly(suite):
    env_id, kwargs = eval_support.env_for(suite, "test", obs_mode="state")
    env = gym.make(env_id, **kwargs)
    for level in (1, 3):
        for episode in lists.load_list(suite, "test", level)[:: len(lists.load_list(suite, "test", level)) // 4][:4]:
            _, info = env.reset(options={"episode": episode})
            assert info["episode_spec"] == episode.to_json()
    env.close()


def test_action_fit_is_explained():
    eval_support.check_action_fit("metaworld-scene", 4)
    with pytest.raises(ValueError, match="7-D but metaworld-scene"):
        eval_support.check_action_fit("metaworld-scene", 7)
    with pytest.raises(ValueError, match="unknown external suite"):
        eval_support.check_action_fit("scene", 7)


@pytest.mark.slow
@pytest.mark.parametrize("suite, split, level", lists.all_lists())
def test_lists_redraw_identically(suite, split, level):
    """The shipped lists are what the current code draws (else bump EXTERNAL_LIST_VERSION and the ids' -vN)."""
    assert lists.checksum(lists.draw_list(suite, split, level)) == lists.list_checksum(suite, split, level)
