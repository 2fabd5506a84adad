"""TriRelVLA reference agent of CSOT-Bench (paper §3), the baselines, the trainer (`csot-train`), and their
csot-eval plugin (`eval_agent`). Agents are the folders of `policies/`, found by `policies.factory`."""

__all__ = ["available_agents", "get_config_class", "get_policy_class"]

from trirelvla_agent.policies.factory import available_agents, get_config_class, get_policy_class
