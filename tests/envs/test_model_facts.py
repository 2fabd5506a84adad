"""Golden model facts per task (Gymnasium's MuJoCo tests do the same): a change here is a new env version.

Regenerate: load each task's first episode of the `scene_train` list with `reset(options={"episode": ...})` and
read `env.unwrapped.scene.model.{nq, nv, nbody, ngeom, nu}`.
"""

import gymnasium as gym
import pytest

import csot_bench  # noqa: F401
from csot_bench.episodes.lists import load_list

GOLDEN = {  # task: (index in scene_train, nq, nv, nbody, ngeom, nu)
    "reach": (0, 23, 21, 19, 20, 9),
    "lift": (15, 30, 27, 20, 21, 9),
    "place-on": (30, 23, 21, 19, 20, 9),
    "place-in": (45, 23, 21, 19, 24, 9),
    "place-beside": (60, 23, 21, 19, 20, 9),
    "push": (75, 23, 21, 19, 20, 9),
    "stack": (90, 23, 21, 19, 20, 9),
}


@pytest.mark.parametrize("task", list(GOLDEN))
def test_golden_model_facts(task):
    index, *facts = GOLDEN[task]
    episode = load_list("scene", "train")[index]
    assert episode.task == task
    env = gym.make("CSOT/Scene-v0", obs_mode="state").unwrapped
    env.reset(options={"episode": episode})
    m = env.scene.model
    assert [m.nq, m.nv, m.nbody, m.ngeom, m.nu] == facts
    assert m.opt.timestep == 0.002 and m.nu == 9  # 7 arm servos + 2 finger servos
    env.close()
