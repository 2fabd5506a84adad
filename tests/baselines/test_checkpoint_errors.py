"""One error path for a checkpoint that cannot be loaded, whatever the agent: a truncated or missing weights file
raises the registry's AgentError naming the file, and csot-eval prints one line and exits 2."""

from __future__ import annotations

import pytest
import torch

from csot_bench.agents import AgentError, make_agent
from csot_bench.eval.cli import main as csot_eval
from tests.baselines.conftest import micro_config
from trirelvla_agent.eval_agent import CheckpointError
from trirelvla_agent.policies.factory import get_policy_class, make_policy_config

CASES = ("sb3-sac", "diffusion-policy")
"""One SB3 agent (state observations, SB3 network) and one image agent."""


@pytest.fixture(scope="module")
def checkpoints(tmp_path_factory, tokenizer) -> dict:
    """name -> folder of a freshly initialised tiny policy of that agent (save_pretrained)."""
    root = tmp_path_factory.mktemp("ckpt")
    torch.manual_seed(0)
    sac = get_policy_class("sb3-sac")(make_policy_config("sb3-sac", task="lift", net_arch=(8, 8)))
    dp = get_policy_class("diffusion-policy")(micro_config("diffusion-policy"), tokenizer=tokenizer)
    return {"sb3-sac": sac.save_pretrained(root / "sb3-sac"), "diffusion-policy": dp.save_pretrained(root / "dp")}


def _copy(src, dst):
    dst.mkdir()
    for f in src.iterdir():
        (dst / f.name).write_bytes(f.read_bytes())
    return dst


@pytest.mark.parametrize("name", CASES)
def test_intact_checkpoint_loads(name, checkpoints):
    assert make_agent(name, str(checkpoints[name])).obs_mode == ("state" if name == "sb3-sac" else "rgb")


@pytest.mark.parametrize("damage", ["truncated", "empty", "missing"])
@pytest.mark.parametrize("name", CASES)
def test_damaged_weights_raise_agent_error_naming_the_file(name, damage, checkpoints, tmp_path, capsys):
    d = _copy(checkpoints[name], tmp_path / "c")
    weights = d / "model.safetensors"
    if damage == "missing":
        weights.unlink()
    else:
        data = weights.read_bytes()
        weights.write_bytes(data[: len(data) // 2] if damage == "truncated" else b"")
    with pytest.raises(CheckpointError, match="model.safetensors") as info:
        make_agent(name, str(d))
    assert isinstance(info.value, AgentError)
    rc = csot_eval(["--agent", name, "--checkpoint", str(d), "--episodes", "1", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(err) == 1 and err[0].startswith("csot-eval: ") and "model.safetensors" in err[0], err
    assert "Traceback" not in err[0]


@pytest.mark.parametrize("name", CASES)
def test_corrupt_config_raises_agent_error_naming_it(name, checkpoints, tmp_path):
    d = _copy(checkpoints[name], tmp_path / "c")
    (d / "config.json").write_text('{"type": ')
    with pytest.raises(CheckpointError, match="config.json is corrupt"):
        make_agent(name, str(d))
