"""Plot titles wrap instead of running off the figure, whatever the agent's name."""

import matplotlib.pyplot as plt
import pandas as pd

from csot_bench.eval import plots


def _summary(agent: str) -> dict:
    rows = [
        {"suite": s, "level": lv, "split": "train" if lv == 0 else "test", "success": 0.5, "ci_low": 0.4,
         "ci_high": 0.6, "episodes": 10}
        for s in ("scene", "object", "task", "compound") for lv in range(4)
    ]  # fmt: skip
    t = pd.DataFrame(rows)
    return {"agent": agent, "by_list": t, "by_suite_split": t.drop_duplicates(["suite", "split"])}


def test_long_agent_names_stay_inside_the_figure(tmp_path, monkeypatch):
    titles = []
    real_savefig = plt.Figure.savefig

    def check(fig, path, **kw):
        fig.canvas.draw()
        box = fig.bbox
        for ax in fig.axes:
            extent = ax.title.get_window_extent()
            titles.append(ax.title.get_text())
            assert extent.x0 >= box.x0 - 1 and extent.x1 <= box.x1 + 1, ax.title.get_text()
        return real_savefig(fig, path, **kw)

    monkeypatch.setattr(plt.Figure, "savefig", check)
    name = "scripted-instruction-blind-with-a-much-longer-checkpoint-name"
    plots.plot_levels(_summary(name), str(tmp_path / "levels.png"))
    plots.plot_axes(_summary(name), str(tmp_path / "axes.png"))
    assert len(titles) == 2 and all("\n" in t for t in titles)
    assert plots._title("random: success per level", 3.6, 9) == "random: success per level"
