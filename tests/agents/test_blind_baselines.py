"""The blind scripted baselines succeed at the chance level their cross-success table gives, far below the expert.

The chance arithmetic is checked on given tables; the measured checks compare a baseline's success on one set of
episodes with the chance computed from a table measured (`csot_bench.audit.cross_success.measure`) on another set
of the same split, within 3 standard deviations of the difference (the baseline's binomial spread and the table's
sampling error together).
"""

import math

import numpy as np
import pytest

from csot_bench.agents import make_agent
from csot_bench.agents.blind import (
    OTHER_RELATION,
    chance_level,
    cross_key,
    episode_chance,
    guess_weights,
    guesses,
)
from csot_bench.audit import cross_success
from csot_bench.episodes.sampler import sample_episode
from csot_bench.suites import get_suite

SUITE, SPLIT, LEVEL = "scene", "test", 1
RELATION_TASKS = ("place-beside", "push")
INSTRUCTION_BLIND, RELATION_BLIND = "scripted-instruction-blind", "scripted-relation-blind"
TABLE_SEEDS = range(1000, 1040)
"""Seeds of the episodes a test measures its cross-success table on (apart from the ones the baseline plays)."""


def _episodes(task: str, n: int) -> list:
    rng = np.random.default_rng([7, sorted(get_suite(SUITE).tasks(SPLIT, LEVEL)).index(task)])
    return [sample_episode(rng, SUITE, SPLIT, LEVEL, task, seed=i) for i in range(n)]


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


def _chance_sd(agent: str, episodes: list, pairs: list) -> float:
    """Standard deviation of `chance_level` from the binomial error of each measured rate (smoothed by one success
    and one failure, so that a rate of 0 or 1 still has a spread)."""
    counts = {(p.guess, p.instructed): p for p in pairs}
    weights: dict = {}
    for episode in episodes:
        for key, w in guess_weights(agent, episode).items():
            weights[key] = weights.get(key, 0.0) + w / len(episodes)
    variance = 0.0
    for key, w in weights.items():
        n, p = counts[key].episodes, (counts[key].successes + 1) / (counts[key].episodes + 2)
        variance += w * w * p * (1 - p) / n
    return math.sqrt(variance)


def _assert_at_chance(name: str, task: str, played: list[bool], episodes: list, pairs: list) -> float:
    chance = chance_level(name, episodes, cross_success.table(pairs))
    rate, n = float(np.mean(played)), len(played)
    sd = math.sqrt(chance * (1 - chance) / n + _chance_sd(name, episodes, pairs) ** 2)
    assert abs(rate - chance) <= 3 * max(sd, 1e-3), (
        f"{name} on {task}: {sum(played)}/{n} = {rate:.3f}, chance {chance:.3f} +- {sd:.3f} (1 sd)"
    )
    return chance


def test_cross_keys_mark_a_relation_other_than_the_instructed_one():
    push = _episodes("push", 1)[0]
    other = next(r for r in ("left of", "right of", "in front of", "behind") if r != push.relation)
    assert cross_key(("push", push.relation), push) == ("push", "push")
    assert cross_key(("push", other), push) == ("push" + OTHER_RELATION, "push")
    assert cross_key(("place-beside", other), push) == ("place-beside" + OTHER_RELATION, "push")
    assert cross_key(("reach", None), push) == ("reach", "push")
    assert cross_key(("stack", "on"), push) == ("stack", "push")


def test_chance_levels_follow_the_cross_table():
    reach, beside, push = _episodes("reach", 1)[0], _episodes("place-beside", 1)[0], _episodes("push", 1)[0]
    # a reach scene draws reach and lift only; the lift expert's touch counts at its measured rate
    assert set(guesses(reach)) == {("reach", None), ("lift", None)}
    table = {("reach", "reach"): 0.9, ("lift", "reach"): 0.6}
    assert episode_chance(INSTRUCTION_BLIND, reach, table) == pytest.approx(0.5 * 0.9 + 0.5 * 0.6)
    assert episode_chance(INSTRUCTION_BLIND, reach, {"reach": 0.9, ("lift", "reach"): 0.6}) == pytest.approx(0.75)
    assert episode_chance(RELATION_BLIND, reach, 0.9) == pytest.approx(0.9)  # nothing to guess: the expert
    # relation-blind: 1/4 the instructed relation, 3/4 another one
    own = {("place-beside", "place-beside"): 0.8, ("place-beside" + OTHER_RELATION, "place-beside"): 0.04}
    assert episode_chance(RELATION_BLIND, beside, own) == pytest.approx(0.25 * 0.8 + 0.75 * 0.04)
    # instruction-blind: every drawn guess at its pair's rate
    keys = {cross_key(g, push) for g in guesses(push)}
    rates = {key: 0.01 * (i + 1) for i, key in enumerate(sorted(keys))}
    expected = sum(p * rates[cross_key(g, push)] for g, p in guesses(push).items())
    assert sum(guesses(push).values()) == pytest.approx(1.0)
    assert sum(guess_weights(INSTRUCTION_BLIND, push).values()) == pytest.approx(1.0)
    assert episode_chance(INSTRUCTION_BLIND, push, rates) == pytest.approx(expected)
    assert chance_level(INSTRUCTION_BLIND, [push, push], rates) == pytest.approx(expected)


def test_a_missing_cross_entry_is_an_error_not_a_zero():
    reach, beside = _episodes("reach", 1)[0], _episodes("place-beside", 1)[0]
    with pytest.raises(ValueError, match=r"'lift' expert on 'reach' instructions"):
        episode_chance(INSTRUCTION_BLIND, reach, {"reach": 1.0, "lift": 1.0})
    with pytest.raises(ValueError, match=r"'lift' expert on 'reach'"):
        chance_level(INSTRUCTION_BLIND, [reach], 1.0)
    with pytest.raises(ValueError, match=r"'place-beside \(other relation\)' expert on 'place-beside'"):
        episode_chance(RELATION_BLIND, beside, {"place-beside": 1.0})
    with pytest.raises(ValueError, match="no expert success rate for task 'reach'"):
        episode_chance(INSTRUCTION_BLIND, reach, {("lift", "reach"): 0.5})
    with pytest.raises(ValueError, match="no chance level"):
        episode_chance("scripted", reach)
    with pytest.raises(ValueError, match="no episodes"):
        chance_level(INSTRUCTION_BLIND, [], 1.0)


def test_instruction_blind_reach_is_at_its_measured_chance_not_one_half():
    """The lift expert closing on the target meets a reach: the chance is above the exact-guess 1/2."""
    pairs, _ = cross_success.measure(SUITE, SPLIT, LEVEL, "reach", TABLE_SEEDS)
    assert {(p.guess, p.instructed) for p in pairs} == {("reach", "reach"), ("lift", "reach")}
    env = get_suite(SUITE).make(SPLIT, obs_mode="state")
    episodes = _episodes("reach", 40)
    played = _play(env, INSTRUCTION_BLIND, episodes)
    env.close()
    chance = _assert_at_chance(INSTRUCTION_BLIND, "reach", played, episodes, pairs)
    lift = cross_success.table(pairs)[("lift", "reach")]
    assert lift > 0.2, f"the lift expert met only {lift:.0%} of reach instructions"
    assert chance > 0.6


def test_the_cross_success_cli_runs_end_to_end(tmp_path, capsys):
    out = tmp_path / "table.json"
    args = ["--suite", SUITE, "--split", SPLIT, "--level", str(LEVEL), "--tasks", "lift", "--episodes", "2"]
    assert cross_success.main([*args, "--json", str(out)]) == 0
    table = cross_success.read_table(str(out))
    assert set(table) == {("lift", "lift"), ("reach", "lift")}
    assert "chance levels" in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.parametrize("task", RELATION_TASKS)
def test_blind_success_on_relation_tasks_is_at_chance_and_far_below_the_expert(task):
    pairs, _ = cross_success.measure(SUITE, SPLIT, LEVEL, task, TABLE_SEEDS)
    expert = cross_success.table(pairs)[(task, task)]
    assert expert >= 0.3, f"the {task} expert succeeded on only {expert:.0%}"
    env = get_suite(SUITE).make(SPLIT, obs_mode="state")
    episodes = _episodes(task, 40)
    played = {name: _play(env, name, episodes) for name in (RELATION_BLIND, INSTRUCTION_BLIND)}
    env.close()
    for name, outcomes in played.items():
        _assert_at_chance(name, task, outcomes, episodes, pairs)
        assert np.mean(outcomes) <= 0.5 * expert, f"{name} on {task}: {np.mean(outcomes):.2f} vs expert {expert:.2f}"
