"""Backbones load from local folders (never a hub); LoRA adapters save and load through peft."""

import pytest
import torch

from trirelvla_agent.policies.common.backbones import build_dinov2, build_qwen3, build_siglip
from trirelvla_agent.policies.trirelvla import TriRelVLAConfig
from trirelvla_agent.policies.trirelvla.modeling_trirelvla import TriRelVLAPolicy


@pytest.fixture(scope="module")
def tiny_dirs(tmp_path_factory):
    torch.manual_seed(0)
    bb = TriRelVLAConfig.from_preset("tiny").backbones
    root = tmp_path_factory.mktemp("backbones")
    models = {
        "siglip": build_siglip(bb["siglip"]),
        "dinov2": build_dinov2(bb["dinov2"]),
        "qwen3": build_qwen3(bb["qwen3"]),
    }
    for name, m in models.items():
        m.save_pretrained(root / name)
    return root, models


def test_tiny_backbones_load_back_from_local_folders(tiny_dirs):
    root, models = tiny_dirs
    x = torch.rand(1, 3, 128, 128)
    for name, build in (("siglip", build_siglip), ("dinov2", build_dinov2)):
        loaded = build({}, path=str(root / name)).eval()
        torch.testing.assert_close(
            loaded(pixel_values=x).last_hidden_state, models[name].eval()(pixel_values=x).last_hidden_state
        )
    q = build_qwen3({}, path=str(root / "qwen3")).eval()
    e = torch.rand(1, 5, 64)
    torch.testing.assert_close(
        q(inputs_embeds=e).last_hidden_state, models["qwen3"].eval()(inputs_embeds=e).last_hidden_state
    )


def test_policy_built_from_local_backbones(tiny_dirs, tokenizer):
    root, models = tiny_dirs
    cfg = TriRelVLAConfig.from_preset(
        "tiny", siglip_path=str(root / "siglip"), dinov2_path=str(root / "dinov2"), qwen3_path=str(root / "qwen3")
    )
    policy = TriRelVLAPolicy(cfg, tokenizer=tokenizer)
    torch.testing.assert_close(policy.llm.embed_tokens.weight, models["qwen3"].embed_tokens.weight)


def test_missing_local_folder_is_an_error_not_a_download(tmp_path):
    with pytest.raises(FileNotFoundError, match="nothing is downloaded"):
        build_qwen3({}, path=str(tmp_path / "Qwen3-4B"))


def test_lora_adapter_saves_and_loads(tiny_dirs, tmp_path):
    from peft import LoraConfig, PeftModel, get_peft_model

    root, _ = tiny_dirs
    base = build_qwen3({}, path=str(root / "qwen3"))
    lora = get_peft_model(base, LoraConfig(r=4, lora_alpha=8, target_modules=["q_proj", "v_proj"]))
    with torch.no_grad():
        for n, p in lora.named_parameters():
            if "lora_B" in n:
                p.normal_(0, 0.05)
    lora.save_pretrained(tmp_path / "adapter")
    assert (tmp_path / "adapter" / "adapter_model.safetensors").is_file()
    again = PeftModel.from_pretrained(build_qwen3({}, path=str(root / "qwen3")), tmp_path / "adapter").eval()
    e = torch.rand(1, 6, 64)
    out = lora.eval()(inputs_embeds=e).last_hidden_state
    torch.testing.assert_close(again(inputs_embeds=e).last_hidden_state, out)
    plain = build_qwen3({}, path=str(root / "qwen3")).eval()(inputs_embeds=e).last_hidden_state
    assert not torch.allclose(plain, out)  # the adapter changes the output
