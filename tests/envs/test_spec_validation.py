"""Bad episode specs and constructor keywords raise ValueError naming the field; good ones pass; an object that
leaves the table lands on the floor and ends the episode."""

import copy
import dataclasses
import json
import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from csot_bench.episodes import lists
from csot_bench.episodes.sampler import sample_episode
from csot_bench.external.episode import ExternalEpisode
from csot_bench.factors import pools
from csot_bench.sim.robot import ROBOT_CONTYPE
from csot_bench.sim.scene import FLOOR_Z
from csot_bench.spec import EpisodeSpec, check_task
from csot_bench.tasks import TASKS


def _base() -> dict:
    """A listed episode with a target, a reference and at least two distractors."""
    for episode in lists.load_list("compound", "test", 3):
        if episode.relation is not None and len(episode.objects) >= 4:
            return episode.to_dict()
    raise AssertionError("no listed episode with a reference and two distractors")


def _set(path: str, value):
    """A mutation setting `path` (`objects[1].size[2]`, `scene.camera_distance`, `level`) to `value`."""

    def apply(data):
        keys = []
        for part in path.replace("]", "").replace("[", ".").split("."):
            keys.append(int(part) if part.isdigit() else part)
        node = data
        for key in keys[:-1]:
            node = node[key]
        if isinstance(node, tuple):  # to_dict keeps tuples
            raise AssertionError("use lists")
        node[keys[-1]] = value

    return apply


def _delete(key):
    return lambda data: data.pop(key)


def _objects(fn):
    def apply(data):
        data["objects"] = fn(data["objects"])

    return apply


def _second_target(objects):
    objects[2]["role"] = "target"
    return objects


def _no_target(objects):
    objects[0]["role"] = "distractor"
    return objects


BAD_SPECS = [
    # (mutation, field named in the message, another substring of the message)
    (_set("objects[0].xy[0]", math.nan), "objects[0].xy[0]", "nan"),
    (_set("objects[0].xy[1]", 0.9), "objects[0].xy[1]", "workspace"),
    (_set("objects[3].xy[0]", -3.0), "objects[3].xy[0]", "workspace"),
    (_set("objects[1].xy[1]", 5.0), "objects[1].xy[1]", "landmark"),
    (_objects(_no_target), "objects[0].role", "'target'"),
    (_objects(_second_target), "objects[2].role", "'distractor'"),
    (_set("objects[0].size[0]", -0.02), "objects[0].size[0]", "-0.02"),
    (_set("objects[1].size[1]", 5.0), "objects[1].size[1]", "category's size"),
    (_set("objects[0].scale", -1.0), "objects[0].scale", "scale bands"),
    (_set("objects[0].scale", 40.0), "objects[0].scale", "40.0"),
    (_set("objects[2].scale", 9.0), "objects[2].scale", "9.0"),
    (_set("objects[0].category", "teapot"), "objects[0].category", "'teapot'"),
    (_set("objects[2].category", "block"), "objects[2].category", "'die'"),
    (_set("objects[0].shape", "sphere"), "objects[0].shape", "'sphere'"),
    (_set("objects[0].rgb", [0.2, 0.3, 1.5]), "objects[0].rgb[2]", "[0.0, 1.0]"),
    (_set("objects[0].rgb", [0.2, 0.3]), "objects[0].rgb", "a list of 3 numbers"),
    (_set("objects[0].color", "mauve"), "objects[0].color", "'red'"),
    (_set("objects[0].material", "velvet"), "objects[0].material", "'matte'"),
    (_set("objects[0].xy", [0.1]), "objects[0].xy", "a list of 2 numbers"),
    (lambda data: data["objects"][1]["size"].append(0.02), "objects[1].size", "numbers"),
    (_set("objects[0].xy", ["0.1", "0.0"]), "objects[0].xy[0]", "'0.1'"),
    (_set("objects[0].scale", "1.0"), "objects[0].scale", "'1.0'"),
    (_set("objects[0].yaw", math.inf), "objects[0].yaw", "inf"),
    (_set("objects[1]", "plate"), "objects[1]", "a dict"),
    (_set("objects", []), "objects", "the target"),
    (_delete("objects"), "missing fields ['objects']", "unknown fields"),
    (_set("extra", 1), "unknown fields ['extra']", "missing fields"),
    (_set("scene.camera_distance", -0.9), "scene.camera_distance", "camera distance bands"),
    (_set("scene.light_intensity", math.inf), "scene.light_intensity", "finite"),
    (_set("scene.table_texture", "marble"), "scene.table_texture", "'light-wood'"),
    (_set("max_steps", 0), "max_steps", "[1, 400]"),
    (_set("max_steps", -5), "max_steps", "-5"),
    (_set("max_steps", 120.0), "max_steps", "an int"),
    (_set("level", 7), "level", "[1, 2, 3]"),
    (_set("level", True), "level", "True"),
    (_set("level", 2.0), "level", "2.0"),
    (_set("suite", "kitchen"), "suite", "'scene'"),
    (_set("split", "val"), "split", "'train'"),
    (_set("task", "juggle"), "task", "'juggle'"),
    (_set("relation", "under"), "relation", "'left of'"),
    (_set("instruction", 42), "instruction", "a non-empty string"),
    (_set("seed", "3"), "seed", "an int"),
]


@pytest.mark.parametrize("mutate,field,message", BAD_SPECS, ids=[f"{b[1]}-{i}" for i, b in enumerate(BAD_SPECS)])
def test_bad_spec_is_rejected_naming_the_field(mutate, field, message):
    data = json.loads(json.dumps(_base()))  # lists, not tuples
    mutate(data)
    for given in (data, json.dumps(data)):
        with pytest.raises(ValueError) as err:
            EpisodeSpec.from_dict(given)
        assert field in str(err.value) and message in str(err.value), str(err.value)
    with pytest.raises(ValueError, match="allowed|fields"):
        EpisodeSpec.from_json(json.dumps(data))


def test_reset_rejects_bad_specs_given_as_dict_json_or_spec():
    env = gym.make("CSOT/Compound-v0", split="test", level=3, obs_mode="state").unwrapped
    good = EpisodeSpec.from_dict(_base())
    env.reset(options={"episode": good})  # a good one resets
    data = good.to_dict()
    data["max_steps"] = 0
    for bad in (data, json.dumps(data), dataclasses.replace(good, max_steps=0)):
        with pytest.raises(ValueError, match="max_steps"):
            env.reset(options={"episode": bad})
    with pytest.raises(ValueError, match=r"objects\[0\].scale"):
        obj = dataclasses.replace(good.objects[0], scale=-2.0)
        env.reset(options={"episode": dataclasses.replace(good, objects=(obj, *good.objects[1:]))})
    # task-specific rules: the relation must be one of the task's, and the reference one it has
    with pytest.raises(ValueError, match="relation"):
        relation = "inside" if good.relation != "inside" else "on"
        env.reset(options={"episode": dataclasses.replace(good, relation=relation)})
    env.close()


def test_check_task_names_the_relation_and_reference():
    good = EpisodeSpec.from_dict(_base())
    check_task(good, TASKS[good.task])
    with pytest.raises(ValueError, match="relation"):
        check_task(good, TASKS["reach"])
    no_reference = dataclasses.replace(good, relation="left of", objects=(good.objects[0], *good.objects[2:]))
    with pytest.raises(ValueError, match=r"objects\[1\].role.*a reference for task 'push'"):
        check_task(no_reference, TASKS["push"])


@pytest.mark.parametrize("suite,split,level", lists.all_lists(external=False))
def test_every_listed_and_sampled_spec_passes(suite, split, level):
    for episode in lists.load_list(suite, split, level):  # loading validates each one
        check_task(episode, TASKS[episode.task])
    rng = np.random.default_rng([11, len(suite), level])
    for i in range(200):
        episode = sample_episode(rng, suite, split, max(level, 1), None, seed=i)
        assert EpisodeSpec.from_json(episode.to_json()) == episode
        check_task(episode, TASKS[episode.task])


def _external_base() -> dict:
    for episode in lists.load_list("fetch-scene", "test", 3):
        if episode.scene.distractors:
            return json.loads(episode.to_json())
    raise AssertionError("no external episode with distractors")


BAD_EXTERNAL = [
    (_set("scene.distractors[0].rgb", [0.5, 2.0, 0.5]), "scene.distractors[0].rgb[1]", "[0.0, 1.0]"),
    (_set("scene.distractors[0].category", "block"), "scene.distractors[0].category", "'die'"),
    (_set("scene.distractors[0].xy", [math.nan, 0.0]), "scene.distractors[0].xy[0]", "nan"),
    (_set("scene.camera_distance", -1.0), "scene.camera_distance", "camera distance"),
    (_set("scene.wall_texture", "moss"), "scene.wall_texture", "'moss'"),
    (_set("suite", "scene"), "suite", "'fetch-scene'"),
    (_set("level", True), "level", "True"),
    (_set("native_seed", -4), "native_seed", "-4"),
    (_set("max_steps", 0), "max_steps", "an int"),
    (_set("instruction", None), "instruction", "a non-empty string"),
    (_set("task", "juggle"), "task", "'reach'"),
]


@pytest.mark.parametrize("mutate,field,message", BAD_EXTERNAL, ids=[b[1] for b in BAD_EXTERNAL])
def test_bad_external_episode_is_rejected_naming_the_field(mutate, field, message):
    data = _external_base()
    mutate(data)
    with pytest.raises(ValueError) as err:
        ExternalEpisode.from_dict(json.dumps(data))
    assert field in str(err.value) and message in str(err.value), str(err.value)


def test_listed_external_episodes_pass():
    for suite, split, level in lists.all_lists(external=True):
        for episode in lists.load_list(suite, split, level):  # loading validates each one
            assert ExternalEpisode.from_dict(episode.to_json()) == episode


@pytest.mark.parametrize(
    "bad,message",
    [
        ({"model_cache": 0}, "model_cache"),
        ({"model_cache": -3}, "model_cache"),
        ({"model_cache": True}, "model_cache"),
        ({"model_cache": 2.0}, "model_cache"),
        ({"level": 2.0}, "unknown level 2.0"),
        ({"level": True}, "unknown level True"),
        ({"split": "test", "level": "2"}, "unknown level '2'"),
        ({"cameras": "agentview"}, "cameras must be a list or tuple"),
        ({"image_size": 128.0}, "image_size"),
        ({"image_size": True}, "image_size"),
        ({"suite": "kitchen"}, "unknown suite"),
        ({"task": 3}, "unknown task"),
    ],
)
def test_bad_constructor_kwargs_name_the_kwarg(bad, message):
    kwargs = {"suite": "scene", **bad}
    with pytest.raises(ValueError, match=message):
        gym.make("CSOT/Scene-v0", **kwargs)


def test_good_kwargs_of_other_int_types_pass():
    env = gym.make("CSOT/Scene-v0", split="test", level=np.int64(2), image_size=np.int64(64), model_cache=np.int32(2))
    env.close()


# --- the floor ------------------------------------------------------------------------------------------------
def _move_object(env, i: int, xyz) -> None:
    qpos = env.get_state(mujoco.mjtState.mjSTATE_QPOS)
    adr = env.scene.obj_qpos[i]
    qpos[adr : adr + 3] = xyz
    env.set_state(qpos, mujoco.mjtState.mjSTATE_QPOS)


@pytest.mark.parametrize("index", [0, 1])
def test_object_pushed_off_the_table_rests_on_the_floor_and_ends_the_episode(index):
    env = gym.make("CSOT/Scene-v0", obs_mode="state").unwrapped
    episodes = [e for e in lists.load_list("scene", "train") if e.relation is not None]
    _, info = env.reset(options={"episode": episodes[0]})
    assert info["object_off_table"] is False
    _, _, _, truncated, info = env.step(np.zeros(7, np.float32))
    assert info["object_off_table"] is False and not truncated
    _move_object(env, index, [0.6, 0.0, 0.1])  # past the table's +x edge (0.45 m)
    for _ in range(40):
        _, reward, terminated, truncated, info = env.step(np.zeros(7, np.float32))
        if truncated:
            break
    assert truncated and not terminated and reward == 0.0
    assert info["object_off_table"] is True and not info["success"]
    # the floor holds it: let it fall the rest of the way and lie there (it fell 490 m in 200 steps before)
    m, d = env.scene.model, env.data
    mujoco.mj_step(m, d, 2000)
    z = d.qpos[env.scene.obj_qpos[index] + 2]
    assert FLOOR_Z - 0.005 < z < FLOOR_Z + 0.2, z
    assert np.abs(d.qvel[env.scene.obj_dof[index] : env.scene.obj_dof[index] + 3]).max() < 0.05
    env.close()


def test_the_floor_collides_with_objects_only():
    env = gym.make("CSOT/Scene-v0", obs_mode="state").unwrapped
    env.reset(seed=0)
    m = env.scene.model
    floor = m.geom("floor").id
    robot_geoms = [g for g in range(m.ngeom) if m.geom_contype[g] == ROBOT_CONTYPE]
    assert robot_geoms
    for g in robot_geoms:
        collide = (m.geom_contype[g] & m.geom_conaffinity[floor]) or (m.geom_contype[floor] & m.geom_conaffinity[g])
        assert not collide
    for geoms in env.scene.obj_geoms:
        g = geoms[0]
        assert (m.geom_contype[g] & m.geom_conaffinity[floor]) or (m.geom_contype[floor] & m.geom_conaffinity[g])
    env.close()


def test_pool_values_added_later_are_read_at_validation_time(monkeypatch):
    """The validator reads the pools when it runs: a material added to them is accepted at once."""
    data = json.loads(json.dumps(_base()))
    data["objects"][0]["material"] = "rubber"
    with pytest.raises(ValueError, match="material"):
        EpisodeSpec.from_dict(data)
    monkeypatch.setitem(pools.MATERIALS, "rubber", (0.1, 0.1))
    assert EpisodeSpec.from_dict(copy.deepcopy(data)).objects[0].material == "rubber"


def test_the_registered_step_limit_is_the_longest_task_limit():
    from csot_bench.envs.registration import MAX_EPISODE_STEPS
    from csot_bench.tasks import TASKS

    assert MAX_EPISODE_STEPS == max(t.max_steps for t in TASKS.values())
