"""Audit of the held-out factors: are they unseen, and do they show?

`python -m csot_bench.audit.factors` prints one row per factor: its train values or range, its test values or
ranges per level, the margin between them, the image distance of its held-out values from the nearest train value
and the pixel change between its extremes; it exits 1 when any check fails. The checks:

- visual discrete factors (table and wall textures, object colours, materials): every held-out value is at least
  IMAGE_DISTANCE_MIN from its nearest train value (`csot_bench.audit.imaging.distance` on rendered crops); a
  held-out texture's pattern also correlates at most PATTERN_CORRELATION_MAX with every train texture of any
  surface (grayscale texture images, mean removed), so a recoloured copy does not pass;
- visual continuous factors (light, camera, object scale): every test band starts the factor's margin
  (`pools.MARGINS`) outside the train range; the level-1 edge nearest the train range changes the image by at
  least NEAREST_CHANGE_MIN from the train edge;
- every visual factor changes its crop by at least VISIBLE_CHANGE_MIN between its extremes (the two most distant
  values of a discrete factor, the ends of a continuous one's full range); the core suites' floor is not in view
  and so is not a factor (it stays `pools.FLOOR_TEXTURE`);
- shapes: every held-out object, stack base, receptacle and distractor is SHAPE_DISTANCE_MIN from every train one
  (`csot_bench.audit.shapes`), and each level-1 Task pair's object from every object its skill is trained with;
- counts and placement: test distractor counts are disjoint from the train ones; the placement rings start the
  placement margin outside the train rectangle.

`tests/factors/` runs the same checks, and draws episodes to check that no train value appears in a test
episode and no test value in a train one, for every object.
"""

from __future__ import annotations

import argparse
import itertools
import sys
from dataclasses import dataclass

import numpy as np

from csot_bench.audit import imaging, shapes
from csot_bench.factors import pools

IMAGE_DISTANCE_MIN = 20.0
"""Least image distance (0..255 units) of a held-out discrete value from every train value."""
PATTERN_CORRELATION_MAX = 0.5
"""Largest pattern correlation of a held-out texture with any train texture."""
VISIBLE_CHANGE_MIN = 4.0
"""Least mean pixel change (0..255 units) on a factor's crop between its extremes."""
NEAREST_CHANGE_MIN = 1.0
"""Least mean pixel change (0..255 units) between a continuous factor's train edge and its nearest test edge."""

SURFACE_CROP = {"table": imaging.CROP_TABLE, "wall": imaging.CROP_WALL}
CONTINUOUS = {
    "light azimuth": (pools.LIGHT["azimuth"], "scene", "light_azimuth", None),
    "light elevation": (pools.LIGHT["elevation"], "scene", "light_elevation", None),
    "light intensity": (pools.LIGHT["intensity"], "scene", "light_intensity", None),
    "light tint": (pools.LIGHT["tint"], "scene", "light_tint", None),
    "camera azimuth": (pools.CAMERA["azimuth"], "scene", "camera_azimuth", None),
    "camera elevation": (pools.CAMERA["elevation"], "scene", "camera_elevation", None),
    "camera distance": (pools.CAMERA["distance"], "scene", "camera_distance", None),
    "scale": (pools.SCALE_RANGES, "build", "scale", imaging.CROP_TARGET),
}
"""Continuous visual factor -> (bands table, where it is set, field, crop label or None for the whole frame)."""


@dataclass
class Row:
    factor: str
    train: str
    test: str
    margin: str = "-"
    nearest: str = "-"
    visible: str = "-"
    ok: bool = True
    note: str = ""


def _fmt_bands(bands) -> str:
    return " u ".join(f"[{lo:g}, {hi:g}]" for lo, hi in bands)


def _gap(band, train) -> float:
    """Distance between interval `band` and interval `train` (negative when they overlap)."""
    return max(band[0] - train[1], train[0] - band[1])


def band_margins(table) -> dict[int, float]:
    """Smallest gap of each level's bands from every train interval."""
    return {lv: min(_gap(b, t) for b in table[lv] for t in table["train"]) for lv in pools.LEVELS}


def texture_pattern(name: str) -> np.ndarray:
    from csot_bench.sim.assets import TEXTURE_SIZE, texture_rgb

    g = np.frombuffer(texture_rgb(name), np.uint8).reshape(TEXTURE_SIZE, TEXTURE_SIZE, 3).astype(float).mean(2)
    g -= g.mean()
    return g / (np.linalg.norm(g) + 1e-12)


def pattern_correlation(a: str, b: str) -> float:
    """Correlation of two textures' grayscale patterns (1: the same pattern, whatever the colours)."""
    return float((texture_pattern(a) * texture_pattern(b)).sum())


def _discrete(prober, factor, values_train, values_test, render, crop, textures=False) -> Row:
    renders = {v: render(v) for v in (*values_train, *values_test)}
    worst, parts, ok = np.inf, [], True
    for v in values_test:
        d = {t: imaging.distance(renders[v], renders[t], crop) for t in values_train}
        near = min(d, key=lambda t: d[t]["distance"])
        part = f"{v}~{near} {d[near]['distance']:.1f}"
        worst = min(worst, d[near]["distance"])
        if textures:
            visible_train = {t for s in pools.TEXTURES.values() for t in s["train"]}
            corr = max(pattern_correlation(v, t) for t in visible_train)
            part += f" r{corr:.2f}"
            ok &= corr <= PATTERN_CORRELATION_MAX
        parts.append(part)
    ok &= worst >= IMAGE_DISTANCE_MIN
    allv = list(renders)
    visible = max(imaging.distance(renders[a], renders[b], crop)["pixel"] for a, b in itertools.combinations(allv, 2))
    ok &= visible >= VISIBLE_CHANGE_MIN
    return Row(
        factor, ", ".join(values_train), ", ".join(values_test), "disjoint", "; ".join(parts), f"{visible:.1f}", ok
    )


def _continuous(prober, factor) -> Row:
    table, where, field, crop = CONTINUOUS[factor]
    margins = band_margins(table)
    need = pools.MARGINS[factor]

    def render(value):
        if where == "scene":
            return prober.render(scene={field: float(value)})
        return _build_prober(scale=float(value)).render()

    tlo, thi = table["train"][0]
    edges = []
    for lo, hi in table[1]:
        edges.append((lo, thi) if lo >= thi else (hi, tlo))
    nearest = min(imaging.distance(render(a), render(b), crop)["pixel"] for a, b in edges)
    allb = [x for lv in ("train", *pools.LEVELS) for band in table[lv] for x in band]
    centre = render(0.5 * (tlo + thi))
    lowest, highest = render(min(allb)), render(max(allb))
    # the ends of the full range, and each end against the train centre (the ends of a direction may coincide)
    visible = max(
        imaging.distance(a, b, crop)["pixel"] for a, b in ((lowest, highest), (centre, lowest), (centre, highest))
    )
    ok = min(margins.values()) >= need - 1e-9 and nearest >= NEAREST_CHANGE_MIN and visible >= VISIBLE_CHANGE_MIN
    test = "; ".join(f"L{lv} {_fmt_bands(table[lv])}" for lv in pools.LEVELS)
    margin = f">= {need:g}: " + " ".join(f"L{lv} {m:.3g}" for lv, m in margins.items())
    return Row(factor, _fmt_bands(table["train"]), test, margin, f"{nearest:.1f}", f"{visible:.1f}", ok)


_BUILT: dict = {}


def _build_prober(**target) -> imaging.Prober:
    """A prober whose target has build fields (scale) changed: one compiled model per value."""
    import dataclasses

    key = tuple(sorted(target.items()))
    if key not in _BUILT:
        p = imaging.Prober.__new__(imaging.Prober)
        base = imaging.probe_episode()
        obj = dataclasses.replace(base.objects[0], **target)
        _init_prober(p, dataclasses.replace(base, objects=(obj,)))
        _BUILT[key] = p
    return _BUILT[key]


def _init_prober(p, episode) -> None:
    import mujoco

    from csot_bench.sim.scene import SceneModel

    shared = imaging.prober()
    p.base = episode
    p.scene = SceneModel(episode, imaging.PROBE_SIZE)
    p.data = mujoco.MjData(p.scene.model)
    p.renderer = shared.renderer
    labels = np.zeros(p.scene.model.ngeom, dtype=np.uint8)
    labels[p.scene.surface_geoms["table"]] = imaging.CROP_TABLE
    labels[p.scene.surface_geoms["wall"]] = imaging.CROP_WALL
    labels[p.scene.obj_geoms[0]] = imaging.CROP_TARGET
    p.labels = labels
    p.renderer.bind(p.scene.model)


class _Bound:
    """Render with a prober, binding its model first (probers share one renderer)."""

    def __init__(self, prober):
        self.prober = prober

    def render(self, **kw):
        self.prober.renderer.bind(self.prober.scene.model)
        return self.prober.render(**kw)


def floor_change(split: str = "train") -> float:
    """Largest pixel change of the agentview between two floor textures over the corners of the camera's train
    range (`split` train) or of its level-3 bands (`test`)."""
    prober = _Bound(imaging.prober())
    a, b = pools.TEXTURES["floor"]["train"][0], pools.TEXTURES["floor"]["test"][0]
    worst = 0.0
    key = "train" if split == "train" else 3
    corners = [[x for band in pools.CAMERA[f][key] for x in band] for f in ("azimuth", "elevation", "distance")]
    for az, el, dist in itertools.product(*corners):
        cam = {"camera_azimuth": az, "camera_elevation": el, "camera_distance": dist}
        ra = prober.render(scene={**cam, "floor_texture": a})
        rb = prober.render(scene={**cam, "floor_texture": b})
        worst = max(worst, imaging.distance(ra, rb, None)["pixel"])
    return worst


def audit() -> list[Row]:
    """Every check, one row per factor."""
    prober = _Bound(imaging.prober())
    rows = []
    for surface in ("table", "wall"):
        rows.append(
            _discrete(
                prober,
                f"{surface} texture",
                pools.TEXTURES[surface]["train"],
                pools.TEXTURES[surface]["test"],
                lambda v, s=surface: prober.render(scene={f"{s}_texture": v}),
                SURFACE_CROP[surface],
                textures=True,
            )
        )
    seen, far = floor_change("train"), floor_change("test")
    rows.append(
        Row(
            "floor texture",
            f"{pools.FLOOR_TEXTURE} (fixed: not a factor)",
            "the same texture",
            "-",
            "-",
            f"train poses {seen:.1f}, L3 poses {far:.1f}",
            seen == 0.0,
        )
    )
    rows.append(
        _discrete(
            prober,
            "object colour",
            pools.COLOR_POOLS["train"],
            pools.COLOR_POOLS["test"],
            lambda v: prober.render(target={"color": v, "rgb": tuple(pools.COLORS[v])}),
            imaging.CROP_TARGET,
        )
    )
    rows.append(
        _discrete(
            prober,
            "material",
            pools.MATERIAL_POOLS["train"],
            pools.MATERIAL_POOLS["test"],
            lambda v: prober.render(target={"material": v}),
            imaging.CROP_TARGET,
        )
    )
    for factor in CONTINUOUS:
        rows.append(_continuous(prober, factor))
        imaging.prober().renderer.bind(imaging.prober().scene.model)
    for kind, names in shapes.held_out_shapes().items():
        parts, ok = [], True
        for n in names:
            near, d = shapes.nearest_train(n)
            parts.append(f"{n}~{near} {d:.2f}")
            ok &= d >= shapes.SHAPE_DISTANCE_MIN
        train = {
            "object": pools.OBJECTS["train"],
            "stack base": pools.STACK_BASES["train"],
            "receptacle": [n for s in pools.RECEPTACLE_POOLS.values() for n in s["train"]],
            "distractor": pools.DISTRACTOR_POOLS["train"],
        }[kind]
        rows.append(
            Row(
                f"{kind} shape",
                ", ".join(train),
                ", ".join(names),
                f"shape >= {shapes.SHAPE_DISTANCE_MIN}",
                "; ".join(parts),
                "-",
                ok,
            )
        )
    parts, ok = [], True
    for task, obj, near, d in shapes.task_pair_twins():
        parts.append(f"{task} {obj}~{near} {d:.2f}")
        ok &= d >= shapes.SHAPE_DISTANCE_MIN
    rows.append(
        Row(
            "task L1 pairs",
            "all other skill x object pairs",
            ", ".join(f"{t} {o}" for t, o in pools.TASK_HELD_OUT[1]["skill_object"]),
            f"shape >= {shapes.SHAPE_DISTANCE_MIN}",
            "; ".join(parts),
            "-",
            ok,
        )
    )
    rows.append(Row("task L2 pairs", "-", ", ".join(f"{t} {r}" for t, r in pools.TASK_HELD_OUT[2]["skill_relation"])))
    rows.append(Row("task L3 relation", "-", ", ".join(pools.TASK_HELD_OUT[3]["relation"])))
    train_counts = set(range(pools.DISTRACTOR_COUNT["train"][0], pools.DISTRACTOR_COUNT["train"][1] + 1))
    lv_counts = {
        lv: set(range(pools.DISTRACTOR_COUNT[lv][0], pools.DISTRACTOR_COUNT[lv][1] + 1)) for lv in pools.LEVELS
    }
    rows.append(
        Row(
            "distractor count",
            f"{sorted(train_counts)}",
            "; ".join(f"L{lv} {sorted(c)}" for lv, c in lv_counts.items()),
            "disjoint",
            "-",
            "-",
            all(not (c & train_counts) for c in lv_counts.values()),
        )
    )
    ring_margin = min(lo for lo, _ in pools.PLACEMENT_RINGS.values())
    rows.append(
        Row(
            "placement (every object)",
            f"x {_fmt_bands([pools.PLACEMENT_TRAIN[0]])} y {_fmt_bands([pools.PLACEMENT_TRAIN[1]])}",
            "; ".join(f"L{lv} {lo:g}-{hi:g} m out" for lv, (lo, hi) in pools.PLACEMENT_RINGS.items()),
            f">= {pools.MARGINS['placement']:g}: {ring_margin:g}",
            "-",
            "-",
            ring_margin >= pools.MARGINS["placement"] - 1e-12,
        )
    )
    return rows


def format_table(rows: list[Row]) -> str:
    head = ("factor", "train", "test per level", "margin", "nearest train (image / shape distance)", "visible", "ok")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        lines.append(
            "| "
            + " | ".join((r.factor, r.train, r.test, r.margin, r.nearest, r.visible, "yes" if r.ok else "NO"))
            + " |"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m csot_bench.audit.factors", description=__doc__.split("\n")[0])
    parser.parse_args(argv)
    rows = audit()
    print(format_table(rows))
    print(
        f"thresholds: image distance >= {IMAGE_DISTANCE_MIN:g}, pattern correlation <= {PATTERN_CORRELATION_MAX:g}, "
        f"visible change >= {VISIBLE_CHANGE_MIN:g}, nearest-edge change >= {NEAREST_CHANGE_MIN:g} (0..255 units, "
        f"{imaging.PROBE_SIZE} px probe), shape distance >= {shapes.SHAPE_DISTANCE_MIN:g}"
    )
    failed = [r.factor for r in rows if not r.ok]
    if failed:
        print(f"FAILED: {', '.join(failed)}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
