"""Held-out visual values differ from every train value in rendered images, and every factor shows."""

import pytest

from csot_bench.audit import factors as audit
from csot_bench.audit import imaging
from csot_bench.factors import pools


@pytest.fixture(scope="module")
def rows():
    return {row.factor: row for row in audit.audit()}


VISUAL = ["table texture", "wall texture", "object colour", "material", *audit.CONTINUOUS]


@pytest.mark.parametrize("factor", VISUAL)
def test_every_visual_factor_passes_the_audit(rows, factor):
    row = rows[factor]
    assert row.ok, f"{factor}: nearest train {row.nearest}, visible change {row.visible}"


def test_every_audited_factor_passes(rows):
    assert [name for name, row in rows.items() if not row.ok] == []


def test_a_recoloured_copy_of_a_train_texture_is_caught():
    # yellow-plaster is cream-plaster with another colour: the pattern check rejects it
    assert audit.pattern_correlation("yellow-plaster", "cream-plaster") > audit.PATTERN_CORRELATION_MAX
    for surface in ("table", "wall"):
        for held in pools.TEXTURES[surface]["test"]:
            for seen in {t for s in pools.TEXTURES.values() for t in s["train"]}:
                assert audit.pattern_correlation(held, seen) <= audit.PATTERN_CORRELATION_MAX, (held, seen)


def test_materials_change_the_target_pixels():
    prober = imaging.prober()
    prober.renderer.bind(prober.scene.model)
    renders = {m: prober.render(target={"material": m}) for m in pools.MATERIALS}
    for held in pools.MATERIAL_POOLS["test"]:
        for seen in pools.MATERIAL_POOLS["train"]:
            d = imaging.distance(renders[held], renders[seen], imaging.CROP_TARGET)
            assert d["pixel"] >= audit.IMAGE_DISTANCE_MIN, (held, seen, d)
