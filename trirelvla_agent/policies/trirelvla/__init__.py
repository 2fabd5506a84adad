"""TriRelVLA (paper §3)."""

from trirelvla_agent.policies.trirelvla.configuration_trirelvla import ABLATIONS, TriRelVLAConfig

__all__ = ["ABLATIONS", "TriRelVLAConfig"]
