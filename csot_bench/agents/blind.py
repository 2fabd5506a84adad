"""Blind scripted baselines: the task experts on simulator state (privileged), with part of the instruction
replaced by a uniform guess. They measure how much of a success rate the scene alone explains.

- `scripted-relation-blind` runs the instructed task's expert with the relation replaced by one drawn uniformly
  from the task's relations (`Task.relations`) with the agent's generator. Tasks with a single relation (place-on,
  place-in, stack) or none (reach, lift) leave nothing to guess: there it is the expert.
- `scripted-instruction-blind` ignores the instruction: it draws a task uniformly from the suite split's tasks
  (`Suite.tasks` of the episode's split and level) that the scene allows, then a relation uniformly from those of
  the drawn task that the scene allows, and runs that task's expert. What the scene allows follows the episode's
  reference object (the experts act on the scene's target and reference, so both are kept): reach and lift need
  only the target; place-on and place-in a receptacle of their relation's pool (plate, tray, board for "on"; bin,
  basket for "inside"); stack a stack base (block, canister, disc); place-beside and push a reference that is an
  object, not a receptacle. A scene without a reference allows only reach and lift.

Chance levels (`chance_level`) come from a cross-success table: rate[(guess, instructed)] is the fraction of
episodes of the instructed task on which the guessed task's expert, run in that scene with the guessed goal (as the
agents do: `dataclasses.replace(episode, task=guess, relation=guess_relation)`) while the env judges the instructed
task, ends in the instructed task's success. The diagonal (task, task) is the expert's own success. The episode
ends at the first step at which the instruction's predicate holds, so what a guessed expert passes through counts,
not only where it ends: the lift expert, still on the target while its fingers close, meets a reach; a push route
goes around the reference in legs, the target resting between them, possibly in the sector of a relation other than
the guessed one; a push's end state may meet place-beside. A guessed task that could have taken the instructed
relation but took another is its own row, "<task> (other relation)" (`cross_key`). The table is measured
(`python -m csot_bench.audit.cross_success` prints it and both chance levels), never assumed:
- relation-blind: 1 / n x rate(task, task) + (n - 1) / n x rate(task (other relation), task), n the number of the
  task's relations (4 for place-beside and push; tasks with one relation need only the diagonal).
- instruction-blind: the sum over the guesses (task, relation) the scene allows of P(task, relation) x
  rate(cross_key(guess), instructed), P(task, relation) = 1 / number of allowed tasks x 1 / number of that task's
  allowed relations. E.g. a reach or lift scene has no reference, so it draws reach and lift only: a reach
  instruction's chance is 1/2 x rate(reach, reach) + 1/2 x rate(lift, reach), not the 1/2 of the exact guess alone.
Where an off-diagonal entry a guess needs is missing, `cross_rate` raises ValueError naming the pair: no pair that
can be drawn is exempt, since no instruction's predicate excludes every state another expert passes through (the
relations' +-30-degree sectors are disjoint, yet a push crosses them; a fumbled grasp can knock the target
anywhere), so a rate of 0 is a measurement too. The pairs that need no entry are never drawn, and that is
provable from what scenes allow: a reach or lift scene draws no task with a reference; the receptacles of place-on
(plate, tray, board) and of place-in (bin, basket) are neither stack bases nor objects, so place-on and place-in
are drawn on their own scenes only (never beside stack, place-beside or push, nor each other), and the stack,
place-beside and push scenes draw no place-on or place-in guess.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from csot_bench.agents.base import Agent
from csot_bench.experts.scripted import EXPERTS
from csot_bench.factors import pools


def _tasks() -> dict[str, Any]:
    from csot_bench.tasks import TASKS  # the task table loads MuJoCo

    return TASKS


def _suite_tasks(episode) -> tuple[str, ...]:
    from csot_bench.suites import get_suite

    return get_suite(episode.suite).tasks(episode.split, max(int(episode.level), 1))


def allowed_relations(task: str, episode) -> tuple[str | None, ...]:
    """The relations of `task` that the scene of `episode` allows (empty: the task is not allowed)."""
    spec = _tasks()[task]
    if spec.reference is None:
        return tuple(spec.relations)
    if episode.relation is None:  # no reference object in the scene
        return ()
    category = episode.object("reference").category
    if spec.reference == "receptacle":
        return tuple(
            r for r in spec.relations if any(category in names for names in pools.RECEPTACLE_POOLS[r].values())
        )
    if spec.reference == "base":
        bases = {c for names in pools.STACK_BASES.values() for c in names}
        return tuple(spec.relations) if category in bases else ()
    return tuple(spec.relations) if category in pools.OBJECT_CATEGORIES else ()


def guesses(episode) -> dict[tuple[str, str | None], float]:
    """(task, relation) -> probability that `scripted-instruction-blind` plays it on `episode`."""
    options = {t: allowed_relations(t, episode) for t in _suite_tasks(episode)}
    options = {t: rs for t, rs in options.items() if rs}
    return {(t, r): 1.0 / len(options) / len(rs) for t, rs in options.items() for r in rs}


OTHER_RELATION = " (other relation)"
"""Suffix of a guessed task's row in the cross-success table when it could have taken the instructed relation but
took another (`cross_key`)."""

CrossTable = Mapping[tuple[str, str], float]
"""(guess, instructed) -> rate: the fraction of the instructed task's episodes whose instruction the guessed expert
meets (see the module docstring); guess is a task name, with OTHER_RELATION for a relation other than the
instructed one."""


def cross_key(guess: tuple[str, str | None], episode) -> tuple[str, str]:
    """The cross-success table's key of playing `guess` (task, relation) on `episode`: (guessed task, instructed
    task), the guessed task marked OTHER_RELATION when the instructed relation is one of its relations but the
    guess took another."""
    task, relation = guess
    if relation != episode.relation and episode.relation in _tasks()[task].relations:
        return task + OTHER_RELATION, episode.task
    return task, episode.task


def cross_rate(expert_success: float | Mapping, key: tuple[str, str]) -> float:
    """The rate of `key` (`cross_key`) in `expert_success`: a cross table (`CrossTable`), a task -> rate mapping of
    the experts' own success, one rate for every expert, or a mapping holding both kinds of keys. The diagonal
    (task, task) falls back to the task's own rate; a missing off-diagonal entry raises ValueError (it is measured,
    never assumed to be 0)."""
    guess, instructed = key
    if isinstance(expert_success, Mapping) and key in expert_success:
        return float(expert_success[key])
    if guess == instructed:
        return _rate(expert_success, guess)
    raise ValueError(
        f"no cross-success rate of the {guess!r} expert on {instructed!r} instructions: pass it as "
        f"expert_success[({guess!r}, {instructed!r})] (measure it with `python -m csot_bench.audit.cross_success`)"
    )


def _rate(expert_success: float | Mapping, task: str) -> float:
    if not isinstance(expert_success, Mapping):
        return float(expert_success)
    if task not in expert_success:
        raise ValueError(
            f"no expert success rate for task {task!r}: give expert_success[{task!r}] or "
            f"expert_success[({task!r}, {task!r})] (given: {sorted(map(str, expert_success))})"
        )
    return float(expert_success[task])


def relation_guesses(episode) -> dict[tuple[str, str | None], float]:
    """(task, relation) -> probability that `scripted-relation-blind` plays it on `episode`."""
    relations = _tasks()[episode.task].relations
    return {(episode.task, r): 1.0 / len(relations) for r in relations}


def guess_weights(agent: str, episode) -> dict[tuple[str, str], float]:
    """Cross-table key (`cross_key`) -> probability that blind baseline `agent` plays a guess of that key on
    `episode`; its chance there is the sum of weight x rate."""
    if agent == RelationBlindAgent.name:
        drawn = relation_guesses(episode)
    elif agent == InstructionBlindAgent.name:
        drawn = guesses(episode)
    else:
        raise ValueError(f"no chance level for agent {agent!r}; valid: {[a.name for a in BLIND_AGENTS]}")
    weights: dict[tuple[str, str], float] = {}
    for guess, p in drawn.items():
        key = cross_key(guess, episode)
        weights[key] = weights.get(key, 0.0) + p
    return weights


def episode_chance(agent: str, episode, expert_success: float | Mapping = 1.0) -> float:
    """Expected success of blind baseline `agent` on `episode`: the sum over its guesses of their probability x
    their cross-success rate (`cross_rate` of `expert_success`: a cross table, task -> own rate, or one rate)."""
    return sum(w * cross_rate(expert_success, key) for key, w in guess_weights(agent, episode).items())


def chance_level(agent: str, episodes: Iterable, expert_success: float | Mapping = 1.0) -> float:
    """Expected success rate of blind baseline `agent` over an episode list (the mean of `episode_chance`)."""
    values = [episode_chance(agent, e, expert_success) for e in episodes]
    if not values:
        raise ValueError("no episodes")
    return float(np.mean(values))


class _BlindAgent(Agent):
    """A task expert on privileged state playing `guess(episode)` instead of the instruction."""

    version = "1"
    privileged = True
    obs_mode = "state"

    def __init__(self, seed: int = 0):
        super().__init__(seed)
        self._env, self._expert, self._goal = None, None, None

    def reset(self) -> None:
        self._env, self._expert, self._goal = None, None, None

    def guess(self, episode) -> tuple[str, str | None]:
        raise NotImplementedError

    def bind(self, env: Any) -> None:
        self._env = env
        task, relation = self.guess(env.episode)
        self._goal = dataclasses.replace(env.episode, task=task, relation=relation)
        self._expert = EXPERTS[task](self.rng)

    def act(self, obs: Any) -> np.ndarray:
        if self._expert is None:
            raise RuntimeError(f"the {self.name} agent acts on simulator state: bind(env) must follow every reset()")
        return self._expert.act(self._env.view, self._goal).astype(np.float32)


class RelationBlindAgent(_BlindAgent):
    """The instructed task's expert with a uniformly drawn relation of the task."""

    name = "scripted-relation-blind"

    def guess(self, episode) -> tuple[str, str | None]:
        relations = _tasks()[episode.task].relations
        return episode.task, relations[int(self.rng.integers(len(relations)))]


class InstructionBlindAgent(_BlindAgent):
    """The expert of a uniformly drawn task the scene allows, with a uniformly drawn relation of it."""

    name = "scripted-instruction-blind"

    def guess(self, episode) -> tuple[str, str | None]:
        options = {t: allowed_relations(t, episode) for t in _suite_tasks(episode)}
        tasks = [t for t, rs in options.items() if rs]
        task = tasks[int(self.rng.integers(len(tasks)))]
        relations = options[task]
        return task, relations[int(self.rng.integers(len(relations)))]


BLIND_AGENTS = (RelationBlindAgent, InstructionBlindAgent)


def _make(cls, seed: int, kwargs: dict[str, Any]) -> _BlindAgent:
    if kwargs:
        raise ValueError(f"the {cls.name} agent takes no options, got {sorted(kwargs)}")
    return cls(seed)


def make_relation_blind_agent(checkpoint: str | None = None, seed: int = 0, **kwargs: Any) -> RelationBlindAgent:
    return _make(RelationBlindAgent, seed, kwargs)


def make_instruction_blind_agent(checkpoint: str | None = None, seed: int = 0, **kwargs: Any) -> InstructionBlindAgent:
    return _make(InstructionBlindAgent, seed, kwargs)
