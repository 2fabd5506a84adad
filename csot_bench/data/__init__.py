"""Demonstration datasets: generation (`csot-generate`), reading, replay and inspection (issue #3)."""

from csot_bench.data.reader import DemoFileError, DemoReader, DemoRef

__all__ = ["DemoFileError", "DemoReader", "DemoRef"]
