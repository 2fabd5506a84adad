"""Agents scored by the evaluation harness: the `Agent` contract, built-ins and the plugin registry.

Built-ins: `random` (uniform actions), `scripted` (the privileged task experts, an upper bound) and its blind
variants `scripted-relation-blind` and `scripted-instruction-blind` (chance baselines, see `blind`). Learned
agents (TriRelVLA and baselines, in `trirelvla_agent`) arrive through a plugin package's one entry point of the
group `csot_bench.agents` (see `registry`). This package never imports torch; listing the agents imports each
plugin's light list of its agents, and a plugin's model code only when one of its agents is made.
"""

from csot_bench.agents.base import Agent
from csot_bench.agents.registry import (
    AgentEntry,
    AgentError,
    MissingCheckpointError,
    UnknownAgentError,
    list_agents,
    make_agent,
)

__all__ = [
    "Agent",
    "AgentEntry",
    "AgentError",
    "MissingCheckpointError",
    "UnknownAgentError",
    "list_agents",
    "make_agent",
]
