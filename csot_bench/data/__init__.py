"""Demonstration datasets: generation (`csot-generate`), reading, replay and inspection."""

from csot_bench.data.reader import DemoFileError, DemoReader, DemoRef

__all__ = ["DemoFileError", "DemoReader", "DemoRef"]
