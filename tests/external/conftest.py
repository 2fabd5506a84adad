import pytest

pytest.importorskip("metaworld", reason="the external suites need the optional extra `external`")
pytest.importorskip("gymnasium_robotics", reason="the external suites need the optional extra `external`")
