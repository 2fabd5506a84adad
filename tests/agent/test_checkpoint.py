"""save_pretrained / from_pretrained: identical actions, safetensors only, clear errors on bad checkpoints."""

import json
import pickle

import numpy as np
import pytest
import torch

from tests.agent.fixtures import observation
from trirelvla_agent.policies.trirelvla import TriRelVLAConfig
from trirelvla_agent.policies.trirelvla.modeling_trirelvla import TriRelVLAPolicy


def _rollout(policy, n=10):
    policy.eval().reset()
    return np.stack([policy.select_action(observation(seed=i)) for i in range(n)])


@pytest.mark.parametrize("stage", [2, 3])
def test_round_trip_gives_identical_actions(make_policy, tokenizer, tmp_path, stage):
    policy = make_policy(seed=1)
    policy.set_stage(stage)  # stage 3 adds LoRA adapters
    with torch.no_grad():  # make the LoRA B matrices non-zero so they matter
        for p in policy.lora_parameters():
            p.normal_(0, 0.02)
    policy.save_pretrained(tmp_path)
    files = {p.name for p in tmp_path.rglob("*") if p.is_file()}
    assert {"model.safetensors", "config.json", "normalization.json"} <= files
    assert all(f.endswith((".safetensors", ".json", ".md")) for f in files), files
    assert (
        json.loads((tmp_path / "normalization.json").read_text())["actions"]["q01"]
        == policy.normalizer.action_q01.tolist()
    )
    loaded = TriRelVLAPolicy.from_pretrained(tmp_path, tokenizer=tokenizer)
    assert loaded.config == policy.config
    np.testing.assert_array_equal(_rollout(policy), _rollout(loaded))
    torch.testing.assert_close(loaded.normalizer.action_q99, policy.normalizer.action_q99)


def test_checkpoint_of_another_configuration_is_refused(make_policy, tmp_path):
    make_policy().save_pretrained(tmp_path)
    with pytest.raises(ValueError, match="d_model"):
        TriRelVLAPolicy.from_pretrained(tmp_path, config=TriRelVLAConfig.from_preset("tiny", d_model=32))
    cfg = json.loads((tmp_path / "config.json").read_text())
    cfg["n_object_queries"] = 6  # weights of 4 queries under a config of 6
    (tmp_path / "config.json").write_text(json.dumps(cfg))
    with pytest.raises(ValueError, match="does not match"):
        TriRelVLAPolicy.from_pretrained(tmp_path)


def test_corrupt_or_pickled_weights_are_refused(make_policy, tmp_path):
    policy = make_policy()
    policy.save_pretrained(tmp_path)
    weights = tmp_path / "model.safetensors"
    data = weights.read_bytes()
    weights.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="corrupt"):
        TriRelVLAPolicy.from_pretrained(tmp_path)
    with weights.open("wb") as f:  # a pickle under the weights' name is never unpickled
        pickle.dump({k: v for k, v in policy.state_dict().items()}, f)
    with pytest.raises(ValueError, match="corrupt"):
        TriRelVLAPolicy.from_pretrained(tmp_path)
    (tmp_path / "config.json").write_text("{not json")
    with pytest.raises(ValueError, match="corrupt"):
        TriRelVLAPolicy.from_pretrained(tmp_path)


def test_directory_without_checkpoint(tmp_path):
    with pytest.raises(ValueError, match="not a TriRelVLA checkpoint"):
        TriRelVLAPolicy.from_pretrained(tmp_path)
