"""The blind scripted baselines succeed at their documented chance level, far below the expert."""

import math

import numpy as np
import pytest

from csot_bench.agents import make_agent
from csot_bench.agents.blind import chance_level, episode_chance, guesses
from csot_bench.episodes.sampler import sample_episode
from csot_bench.suites import get_suite

SUITE, SPLIT, LEVEL = "scene", "test", 1
RELATION_TASKS = ("place-beside", "push")
PER_TASK = 40


def _episodes(task: str) -> list:
    rng = np.random.default_rng([7, RELATION_TASKS.index(task)])
    return [sample_episode(rng, SUITE, SPLIT, LEVEL, task, seed=i) for i in range(PER_TASK)]


def _play(env, name: str, episodes: list) -> list[bool]:
    agent = make_agent(name, seed=0)
    out = []
    for i, spec in enumerate(episodes):
        obs, _ = env.reset(options={"episode": spec})
        agent.seed([11, i])
        agent.reset()
        agent.bind(env.unwrapped)
        while True:
            obs, _, terminated, truncated, _ = env.step(agent.act(obs))
            if terminated or truncated:
                break
        out.append(bool(terminated))
    return out


def _binomial_interval(n: int, p: float, mass: float = 0.99) -> tuple[int, int]:
    """Central `mass` interval of Binomial(n, p): the smallest lo and hi with P(X < lo), P(X > hi) <= tail."""
    tail = (1.0 - mass) / 2
    pmf = [math.comb(n, k) * p**k * (1 - p) ** (n - k) for k in range(n + 1)]
    cdf = np.cumsum(pmf)
    lo = int(np.searchsorted(cdf, tail, side="right"))
    hi = int(np.searchsorted(cdf, 1.0 - tail, side="left"))
    return lo, min(hi, n)


@pytest.fixture(scope="module")
def outcomes():
    env = get_suite(SUITE).make(SPLIT, obs_mode="state")
    episodes = {t: _episodes(t) for t in RELATION_TASKS}
    played = {
        "scripted": {t: _play(env, "scripted", episodes[t]) for t in RELATION_TASKS},
        "scripted-relation-blind": {t: _play(env, "scripted-relation-blind", episodes[t]) for t in RELATION_TASKS},
        "scripted-instruction-blind": {"push": _play(env, "scripted-instruction-blind", episodes["push"])},
    }
    env.close()
    return episodes, played


def test_chance_levels_follow_their_definitions():
    beside, push = _episodes("place-beside")[0], _episodes("push")[0]
    assert episode_chance("scripted-relation-blind", beside) == 0.25
    assert episode_chance("scripted-relation-blind", push, {"push": 0.8}) == pytest.approx(0.2)
    p = guesses(push)
    assert sum(p.values()) == pytest.approx(1.0)
    assert episode_chance("scripted-instruction-blind", push) == pytest.approx(p[("push", push.relation)])
    with pytest.raises(ValueError, match="no chance level"):
        episode_chance("scripted", push)


@pytest.mark.parametrize(
    "name,task",
    [
        ("scripted-relation-blind", "place-beside"),
        ("scripted-relation-blind", "push"),
        ("scripted-instruction-blind", "push"),
    ],
)
def test_blind_success_is_at_chance_and_far_below_the_expert(outcomes, name, task):
    episodes, played = outcomes
    expert = float(np.mean(played["scripted"][task]))
    assert expert >= 0.3, f"the {task} expert succeeded on only {expert:.0%}"
    chance = chance_level(name, episodes[task], {task: expert})
    successes = sum(played[name][task])
    lo, hi = _binomial_interval(PER_TASK, chance)
    assert lo <= successes <= hi, (
        f"{name} on {task}: {successes}/{PER_TASK}, expert {expert:.2f}, chance {chance:.3f}, [{lo}, {hi}]"
    )
    assert successes <= 0.5 * sum(played["scripted"][task])
