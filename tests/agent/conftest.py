"""Shared fixtures of the agent tests: offline hub, a tiny demo file, tiny TriRelVLA policies."""

from __future__ import annotations

import os

os.environ["HF_HUB_OFFLINE"] = "1"
os.environ["TRANSFORMERS_OFFLINE"] = "1"

import pytest  # noqa: E402
import torch  # noqa: E402
from torch.utils.data import default_collate  # noqa: E402

from tests.agent.fixtures import write_demo_file  # noqa: E402
from trirelvla_agent.data import DemoWindowDataset  # noqa: E402
from trirelvla_agent.policies.trirelvla import TriRelVLAConfig  # noqa: E402
from trirelvla_agent.policies.trirelvla.modeling_trirelvla import TriRelVLAPolicy  # noqa: E402

torch.set_num_threads(1)  # OpenMP threads spin badly when the CPU is shared; one is robust


@pytest.fixture(scope="session")
def demo_file(tmp_path_factory) -> str:
    return write_demo_file(str(tmp_path_factory.mktemp("demos") / "demos.hdf5"), n_demos=2, T=12, seed=0)


@pytest.fixture(scope="session")
def dataset(demo_file) -> DemoWindowDataset:
    return DemoWindowDataset([demo_file], action_horizon=8)


@pytest.fixture()
def batch(dataset) -> dict:
    return default_collate([dataset[i] for i in (0, 5, 13, 20)])


@pytest.fixture(scope="session")
def tokenizer():
    from trirelvla_agent.policies.common.backbones import build_tokenizer

    return build_tokenizer()


@pytest.fixture()
def make_policy(dataset, tokenizer):
    def make(seed: int = 0, **overrides) -> TriRelVLAPolicy:
        torch.manual_seed(seed)
        policy = TriRelVLAPolicy(TriRelVLAConfig.from_preset("tiny", **overrides), tokenizer=tokenizer)
        policy.set_normalization(dataset.stats)
        return policy

    return make
