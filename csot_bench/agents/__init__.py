"""Agents scored by the evaluation harness: the `Agent` contract, built-ins and the plugin registry.

Built-ins: `random` (uniform actions) and `scripted` (the privileged task experts, an upper bound). Learned
agents (TriRelVLA and baselines, in `trirelvla_agent`) arrive as plugins of the entry-point group
`csot_bench.agents`; this package never imports torch or `trirelvla_agent`.
"""

from csot_bench.agents.base import Agent
from csot_bench.agents.registry import AgentError, MissingCheckpointError, UnknownAgentError, list_agents, make_agent

__all__ = ["Agent", "AgentError", "MissingCheckpointError", "UnknownAgentError", "list_agents", "make_agent"]
