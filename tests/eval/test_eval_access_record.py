"""The run's provenance records the agent's observation access, and that record equals what the agent was
actually handed (every key it saw, masks or state), so a submission's `privileged` can be checked against it."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from eval_helpers import small_config

from csot_bench.agents import Agent
from csot_bench.eval.runner import PROVENANCE_FILE, run_eval
from csot_bench.eval.submit import STATE_KEY, implied_privileged


class Probe(Agent):
    """Records every observation key it was shown (STATE_KEY for the flat state vector)."""

    name = "probe"

    def __init__(self, obs_mode: str, privileged: bool):
        super().__init__()
        self.obs_mode, self.privileged = obs_mode, privileged
        self.keys: set[str] = set()

    def act(self, obs):
        self.keys |= set(obs) if isinstance(obs, dict) else {STATE_KEY}
        return np.zeros(7, np.float32)


@pytest.mark.parametrize("obs_mode, privileged", [("rgbd", False), ("state", False), ("rgb", True), ("state", True)])
def test_access_record_is_what_the_agent_saw(tmp_path, obs_mode, privileged):
    probe = Probe(obs_mode, privileged)
    cfg = small_config(str(tmp_path), agent="probe", suite="object", split="train", episodes=1, image_size=32)
    (rec,) = run_eval(cfg, agent=probe)
    with open(os.path.join(str(tmp_path), PROVENANCE_FILE)) as f:
        access = json.load(f)["agent_access"]
    assert access["obs_keys"] == sorted(probe.keys)
    assert (access["name"], access["privileged"], access["obs_mode"]) == ("probe", privileged, obs_mode)
    assert access["masks"] == any(k.endswith("_mask") for k in probe.keys)
    assert access["state"] == (STATE_KEY in probe.keys)
    assert implied_privileged(access) == privileged == rec["privileged"]
