"""Evaluation harness: `csot-eval` runs an agent on the fixed episode lists and summarises the results.

Modules: `config` (EvalConfig), `selection` (which episodes, sharding), `worker` (one episode in a process),
`results` (JSONL, resume), `runner` (the process pool), `stats` (Wilson intervals), `summary` (tables, gaps),
`plots`, `video`, `submit` (leaderboard file), `merge` (shards), `cli`.
"""
