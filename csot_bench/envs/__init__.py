"""Gymnasium environments of CSOT-Bench (`import csot_bench` registers them)."""

from csot_bench.envs.registration import SUITE_IDS

__all__ = ["SUITE_IDS"]
