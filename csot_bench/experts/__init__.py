"""Scripted experts (privileged state) and the recorder the demonstration generator uses."""

from csot_bench.experts.scripted import EXPERTS, Expert

__all__ = ["EXPERTS", "Expert"]
