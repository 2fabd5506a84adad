"""TriRelVLA reference agent of CSOT-Bench (paper §3) and the shared agent registry and trainer."""

__all__ = ["available_agents", "get_agent"]

from trirelvla_agent.registry import available_agents, get_agent
