"""Fixed evaluation lists of the external suites: checksummed, rebuildable, what csot-eval needs."""

import dataclasses
import json
import os

import pytest

import csot_bench  # noqa: F401
from csot_bench.episodes import lists
from csot_bench.episodes.store import ListStore
from csot_bench.external.episode import ExternalEpisode
from csot_bench.suites import SUITES, get_suite, suite_names


def test_every_list_loads_with_its_checksum():
    for suite, split, level in lists.all_lists(external=True):
        episodes = lists.load_list(suite, split, level)
        assert len(episodes) > 0 and lists.list_checksum(suite, split, level) == lists.checksum(episodes)
        assert all(e.suite == suite and e.split == split for e in episodes)
        assert {e.level for e in episodes} == {level}
        for e in episodes:
            assert e.task and e.instruction and e.max_steps > 0 and isinstance(e.seed, int)


def test_a_changed_list_is_refused(tmp_path, monkeypatch):
    folder = get_suite("fetch-scene").store.folder
    src = os.path.join(folder, "fetch-scene_train.json")
    data = json.load(open(src))
    data[0]["native_seed"] += 1
    for name in os.listdir(folder):
        (tmp_path / name).write_text(open(os.path.join(folder, name)).read())
    (tmp_path / "fetch-scene_train.json").write_text(json.dumps(data))
    store = ListStore(str(tmp_path), ExternalEpisode.from_dict, "test lists")
    monkeypatch.setitem(SUITES, "fetch-scene", dataclasses.replace(get_suite("fetch-scene"), store=store))
    with pytest.raises(ValueError, match="checksum"):
        lists.load_list("fetch-scene", "train")


@pytest.mark.parametrize("suite", suite_names(external=True))
def test_listed_episodes_rebuild_exactly(suite):
    env = get_suite(suite).make("test", obs_mode="state")
    for level in (1, 3):
        for episode in lists.load_list(suite, "test", level)[:: len(lists.load_list(suite, "test", level)) // 4][:4]:
            _, info = env.reset(options={"episode": episode})
            assert info["episode_spec"] == episode.to_json()
    env.close()


def test_action_fit_is_explained():
    get_suite("metaworld-scene").check_action_fit(4)
    with pytest.raises(ValueError, match="7-D but metaworld-scene"):
        get_suite("metaworld-scene").check_action_fit(7)
    with pytest.raises(ValueError, match="unknown external suite"):
        get_suite("scene").check_action_fit(7)


@pytest.mark.slow
@pytest.mark.parametrize("suite, split, level", lists.all_lists(external=True))
def test_lists_redraw_identically(suite, split, level):
    """The shipped lists are what the current code draws (else bump EXTERNAL_LIST_VERSION and the ids' -vN)."""
    assert lists.checksum(lists.draw_list(suite, split, level)) == lists.list_checksum(suite, split, level)


@pytest.mark.parametrize("suite", suite_names(external=True))
def test_no_listed_episode_is_solved_at_reset(suite):
    """Holding still for one step must not score a listed episode (Fetch's native scenes sometimes start solved)."""
    import numpy as np

    for split, level in (("train", 0), ("test", 1)):
        env = get_suite(suite).make(split, level=max(level, 1), obs_mode="state")
        for episode in lists.load_list(suite, split, level):
            env.reset(options={"episode": episode})
            info = env.step(np.zeros(env.action_space.shape, env.action_space.dtype))[4]
            assert not info["success"], f"{suite} {episode.task} seed {episode.seed} succeeds without acting"
        env.close()
