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

Chance levels (`chance_level`), given the experts' success rates and that outcomes of different goals exclude
each other (the relations' +-30-degree sectors are disjoint; the place, push, reach and lift predicates differ):
- relation-blind: expert success x 1 / number of the task's relations (1/4 for place-beside and push).
- instruction-blind: the sum over the guesses that meet the instruction of P(guess) x the guessed expert's
  success, P(task, relation) = 1 / number of allowed tasks x 1 / number of that task's allowed relations. A guess
  meets the instruction when it equals it, and also when it is push with the instructed relation for a
  place-beside instruction (a push's end state meets place-beside's predicate). A lift scene has no reference, so
  its guesses are reach and lift only (no pick-and-place expert, which would hold the target up on its way).
  E.g. on a train scene: reach and lift 1/2, place-on and place-in 1/3 (reach, lift, the place task), stack 1/5,
  place-beside 1/8 or 1/10 and push 1/16 or 1/20 (without or with stack allowed by the reference), with every
  expert at 100%.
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


def meets(guess: tuple[str, str | None], episode) -> bool:
    """Whether the expert of `guess`, when it succeeds, also meets the instruction of `episode` (see the module
    docstring)."""
    task, relation = guess
    if (task, relation) == (episode.task, episode.relation):
        return True
    return episode.task == "place-beside" and (task, relation) == ("push", episode.relation)


def _rate(expert_success: float | Mapping[str, float], task: str) -> float:
    if not isinstance(expert_success, Mapping):
        return float(expert_success)
    if task not in expert_success:
        raise ValueError(f"no expert success rate for task {task!r} (given: {sorted(expert_success)})")
    return float(expert_success[task])


def episode_chance(agent: str, episode, expert_success: float | Mapping[str, float] = 1.0) -> float:
    """Expected success of blind baseline `agent` on `episode`, given the experts' success rates (one for all, or
    task -> rate)."""
    if agent == RelationBlindAgent.name:
        return _rate(expert_success, episode.task) / len(_tasks()[episode.task].relations)
    if agent == InstructionBlindAgent.name:
        return sum(p * _rate(expert_success, g[0]) for g, p in guesses(episode).items() if meets(g, episode))
    raise ValueError(f"no chance level for agent {agent!r}; valid: {[a.name for a in BLIND_AGENTS]}")


def chance_level(agent: str, episodes: Iterable, expert_success: float | Mapping[str, float] = 1.0) -> float:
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
