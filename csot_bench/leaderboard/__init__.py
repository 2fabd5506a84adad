"""Leaderboard: validated submission files in `leaderboards/`, and the README table generated from them.

`csot-leaderboard validate FILE...` (schema + semantic checks), `csot-leaderboard render` (writes
`leaderboards/README.md`). The paper's reported numbers live apart in `leaderboards/paper_reported.json`.
"""
