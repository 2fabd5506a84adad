"""Gymnasium environments of CSOT-Bench (`import csot_bench` registers them; `csot_bench.suites` lists them)."""
