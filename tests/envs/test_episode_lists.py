"""The released evaluation episode lists are intact and still what the sampler draws."""

import collections
import json

import numpy as np
import pytest

from csot_bench.episodes import lists
from csot_bench.spec import EpisodeSpec
from csot_bench.suites import get_suite


@pytest.mark.parametrize("suite,split,level", lists.all_lists(external=False))
def test_list_matches_manifest_and_sampler(suite, split, level):
    episodes = lists.load_list(suite, split, level)
    assert lists.checksum(episodes) == lists.list_checksum(suite, split, level)
    # A change of the sampler or the pools under a released version must bump EPISODE_LIST_VERSION.
    assert lists.checksum(lists.draw_list(suite, split, level)) == lists.list_checksum(suite, split, level)
    counts = collections.Counter(e.task for e in episodes)
    assert set(counts) == set(get_suite(suite).tasks(split, max(level, 1)))
    assert set(counts.values()) == {get_suite(suite).list_episodes_per_task(split, level)}
    assert all(e.suite == suite and e.split == split and e.level == level for e in episodes)


def test_spec_json_round_trip_is_exact():
    for episode in lists.load_list("compound", "test", 3)[:20]:
        assert EpisodeSpec.from_dict(json.loads(episode.to_json())) == episode


def test_bad_spec_is_rejected_with_the_field_named():
    data = lists.load_list("scene", "train")[0].to_dict()
    del data["scene"]["camera_azimuth"]
    with pytest.raises(ValueError, match="camera_azimuth"):
        EpisodeSpec.from_dict(data)
    with pytest.raises(ValueError, match="no episode list"):
        lists.load_list("scene", "test", 7)


@pytest.mark.parametrize("suite,split,level", [("scene", "train", 0), ("object", "test", 2), ("compound", "test", 2)])
def test_no_listed_episode_is_solved_at_reset(suite, split, level):
    """A listed episode whose goal already holds would score any agent, random included."""
    import gymnasium as gym

    env = gym.make(get_suite(suite).env_id, split=split, level=max(level, 1), obs_mode="state").unwrapped
    for episode in lists.load_list(suite, split, level):
        env.reset(options={"episode": episode})
        _, _, terminated, _, info = env.step(np.array([0, 0, 0, 0, 0, 0, -1], np.float32))
        assert not info["success"], f"{episode.task} {episode.instruction!r} succeeds without acting"
    env.close()
