"""Protocol: what agents see (masks and state withheld unless privileged), and errors inside an agent."""

from __future__ import annotations

import numpy as np
from eval_helpers import small_config

from csot_bench.agents import Agent
from csot_bench.episodes.lists import load_list
from csot_bench.eval.runner import run_eval
from csot_bench.eval.selection import stride_indices


class Probe(Agent):
    """Records every observation key it was shown and whether it was bound to the simulator."""

    name = "probe"

    def __init__(self, obs_mode="rgb", privileged=False):
        super().__init__()
        self.obs_mode, self.privileged = obs_mode, privileged
        self.keys: set[str] = set()
        self.types: set[str] = set()
        self.bound = 0

    def bind(self, env):
        self.bound += 1

    def act(self, obs):
        self.types.add(type(obs).__name__)
        if isinstance(obs, dict):
            self.keys |= set(obs)
        return np.zeros(7, np.float32)


def _run(tmp_path, agent, **kw):
    cfg = small_config(str(tmp_path), agent="probe", suite="object", split="train", episodes=1, image_size=32, **kw)
    return run_eval(cfg, agent=agent)


def test_masks_withheld_from_a_non_privileged_agent(tmp_path):
    probe = Probe("rgbd")
    (rec,) = _run(tmp_path, probe)
    assert not any(k.endswith("_mask") for k in probe.keys)
    assert {
        "agentview_rgb",
        "wrist_rgb",
        "agentview_depth",
        "wrist_intrinsics",
        "wrist_extrinsics",
        "proprio",
        "instruction",
    } <= probe.keys
    assert probe.bound == 0 and rec["privileged"] is False and rec["steps"] > 0


def test_state_withheld_from_a_non_privileged_state_agent(tmp_path):
    probe = Probe("state")
    _run(tmp_path, probe)
    assert probe.keys == {"proprio"} and probe.types == {"dict"} and probe.bound == 0


def test_privileged_agent_sees_masks_and_is_marked(tmp_path):
    probe = Probe("rgb", privileged=True)
    (rec,) = _run(tmp_path, probe)
    assert {"agentview_mask", "wrist_mask"} <= probe.keys and probe.bound == 1 and rec["privileged"] is True


class Flaky(Agent):
    """Raises in the 5th step of every episode whose instruction mentions a fixed word."""

    name, obs_mode = "flaky", "state"

    def reset(self):
        self.t = 0

    def act(self, obs):
        self.t += 1
        if self.t == 5 and self.fail_next:
            raise RuntimeError("boom in the policy")
        return np.zeros(7, np.float32)


def test_an_agent_that_raises_is_a_failure_and_the_run_goes_on(tmp_path):
    agent = Flaky()
    calls = {"n": 0}
    real_reset = agent.reset

    def reset():
        calls["n"] += 1
        agent.fail_next = calls["n"] == 2  # the second episode fails
        real_reset()

    agent.reset = reset
    cfg = small_config(str(tmp_path), agent="flaky", suite="task", split="train", episodes=3)
    recs = run_eval(cfg, agent=agent)
    assert [r["index"] for r in recs] == stride_indices(len(load_list("task", "train")), 3)
    assert recs[1]["success"] is False and recs[1]["steps"] == 4
    assert recs[1]["error"] == "agent.act: RuntimeError: boom in the policy"
    assert recs[0]["error"] is None and recs[2]["error"] is None and recs[2]["steps"] == recs[2]["max_steps"]
