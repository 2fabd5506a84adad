"""The paper's reported numbers (Table 1 of trirelvla.tex), kept apart from scores measured here.

`python -m csot_bench.leaderboard.paper PAPER.tex` extracts the table from the LaTeX source into
`leaderboards/paper_reported.json` (so no number is typed in); `check_paper_file` validates that file.
"""

from __future__ import annotations

import argparse
import json
import os
import re
from typing import Any

from csot_bench.leaderboard.paths import leaderboard_dir

LIBERO = ["spatial", "object", "goal", "long", "average"]
CSOT_REAL = ["scene", "object", "task", "average"]
NOTE = (
    "Success rates (%) reported by the paper on its real-robot CSOT-Bench and on LIBERO after fine-tuning. "
    "They were NOT measured on this simulated benchmark and are NOT comparable with the simulated scores in "
    "leaderboards/submissions/. Extracted from the paper's LaTeX table by csot_bench.leaderboard.paper."
)


def extract_table1(tex: str) -> list[dict[str, Any]]:
    """Rows {group, method, libero{...}, csot_bench_real{...}} of the table labelled tab:comparison."""
    body = tex[tex.index("Quantitative results of VLAs for fine-tuned") : tex.index(r"\label{tab:comparison}")]
    rows, group = [], None
    for chunk in body.split(r"\\")[1:]:
        cells = re.findall(r"\\multirow\{\d+\}\{\*\}\{(.*?)\}\}", chunk)
        if len(cells) < 11:
            continue
        try:
            values = [_number(x) for x in cells[2:11]]
        except ValueError:  # a header row
            continue
        group = cells[0] or group
        method = re.sub(r"\s*\\cite\{[^}]*\}?", "", cells[1]).strip()
        rows.append(
            {
                "group": group,
                "method": method,
                "libero": dict(zip(LIBERO, values[:5])),
                "csot_bench_real": dict(zip(CSOT_REAL, values[5:])),
            }
        )
    if not rows:
        raise ValueError("no rows found in the table tab:comparison")
    return rows


def _number(cell: str) -> float | None:
    cell = re.sub(r"\\(textbf|underline)\{", "", cell).replace("}", "").strip()
    return None if cell == "--" else float(cell)


def paper_file(rows: list[dict[str, Any]]) -> dict[str, Any]:
    return {
        "reported_by_paper": True,
        "comparable": False,
        "note": NOTE,
        "source": "TriRelVLA paper, Table 1 (tab:comparison): 'Quantitative results of VLAs for fine-tuned "
        "robotic manipulation tasks'",
        "metric": "task success rate (%)",
        "rows": rows,
    }


def check_paper_file(data: dict[str, Any]) -> None:
    """Raise ValueError unless the file is flagged reported-by-paper and not comparable, with values in [0, 100]."""
    if data.get("reported_by_paper") is not True or data.get("comparable") is not False:
        raise ValueError("the paper's numbers must be flagged reported_by_paper: true and comparable: false")
    if "not comparable" not in data.get("note", "").lower():
        raise ValueError("the paper's numbers need a note saying they are not comparable with simulated scores")
    for row in data["rows"]:
        for part in ("libero", "csot_bench_real"):
            for key, v in row[part].items():
                if v is not None and not 0 <= v <= 100:
                    raise ValueError(f"{row['method']} {part}.{key} = {v} is outside [0, 100]")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("tex")
    p.add_argument("--out", default=os.path.join(leaderboard_dir(), "paper_reported.json"))
    args = p.parse_args(argv)
    with open(args.tex) as f:
        data = paper_file(extract_table1(f.read()))
    check_paper_file(data)
    with open(args.out, "w") as f:
        json.dump(data, f, indent=1)
        f.write("\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
