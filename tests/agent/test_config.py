import json

import pytest

from trirelvla_agent.policies.trirelvla import ABLATIONS, TriRelVLAConfig


@pytest.mark.parametrize("preset", ["tiny", "small", "paper"])
def test_presets_round_trip_through_json(preset):
    cfg = TriRelVLAConfig.from_preset(preset)
    back = TriRelVLAConfig.from_dict(json.loads(cfg.to_json()))
    assert back == cfg
    assert cfg.grid_size >= 8


def test_paper_preset_sizes_and_learning_rates():
    cfg = TriRelVLAConfig.from_preset("paper")
    assert cfg.backbones["qwen3"]["hidden_size"] == 2560 and cfg.backbones["qwen3"]["num_hidden_layers"] == 36
    assert cfg.backbones["siglip"]["hidden_size"] == 1152 and cfg.backbones["dinov2"]["hidden_size"] == 1024
    assert cfg.stage_lr == (1e-4, 2e-5, 1e-5) and cfg.stage_batch_size == (64, 32, 32)


@pytest.mark.parametrize(
    "field, value",
    [
        ("preset", "huge"),
        ("architecture", "mlp"),
        ("components", ("object", "scene")),
        ("components", ()),
        ("bottleneck_tokens", 0),
        ("graph_heads", 3),
        ("n_action_steps", 99),
        ("contact_radius", -1.0),
    ],
)
def test_bad_values_raise_naming_them(field, value):
    with pytest.raises(ValueError, match=field):
        TriRelVLAConfig(**{field: value})


def test_unknown_field_in_saved_config_is_an_error():
    data = json.loads(TriRelVLAConfig().to_json())
    data["no_such_field"] = 1
    with pytest.raises(ValueError, match="no_such_field"):
        TriRelVLAConfig.from_dict(data)


def test_every_ablation_is_a_valid_config():
    for name, overrides in ABLATIONS.items():
        cfg = TriRelVLAConfig.from_preset("tiny", **overrides)
        for key, value in overrides.items():
            assert getattr(cfg, key) == value, name
