"""The family contract every tool relies on: registry, splits, Task immutability, descriptor validation."""

from __future__ import annotations

import importlib.metadata
import math

import numpy as np
import pytest

from pacman_ros.tasks.family import MAX_DESCRIPTION_CHARS, DescriptorError, Task
from pacman_ros.tasks.halfcheetah_vel import HalfCheetahVelFamily
from pacman_ros.tasks.humanoid_dir import HumanoidDirFamily
from pacman_ros.tasks.registry import GROUP, family_names, get_family

NAMES = ["halfcheetah_fwdback", "halfcheetah_vel", "humanoid_dir", "metaworld_mt50", "metaworld_mt50_phi3"]


def test_registry_lists_every_family_and_refuses_unknown_names() -> None:
    built_in = importlib.metadata.distribution("pacman-ros").entry_points.select(group=GROUP)
    assert sorted(ep.name for ep in built_in) == sorted(NAMES)  # pyproject.toml registers the built-ins
    assert set(NAMES) <= set(family_names())  # beside them, any plugin installed in the venv (the example's)
    with pytest.raises(DescriptorError, match="halfcheetah_vel"):
        get_family("cheetah")
    assert get_family("halfcheetah_vel") is get_family("halfcheetah_vel")


@pytest.mark.parametrize("name", NAMES)
def test_splits_are_disjoint_and_well_formed(name: str) -> None:
    family = get_family(name)
    train, test = family.tasks("train"), family.tasks("test")
    assert train and test
    assert not {t.task_id for t in train} & {t.task_id for t in test}
    assert [t.task_id for t in family.tasks("all")] == [t.task_id for t in train + test]
    for task in train + test:
        assert task.params.dtype == np.float64 and task.params.shape == (family.param_dim,)
        assert family.get_task(task.task_id) is task or family.get_task(task.task_id).task_id == task.task_id
    assert family.params_matrix("train").shape == (len(train), family.param_dim)
    with pytest.raises(DescriptorError, match="split"):
        family.tasks("validation")


def test_task_params_are_a_read_only_float64_copy() -> None:
    source = np.array([1.5], dtype=np.float32)
    task = Task("vel_1.500", source)
    source[0] = 2.0
    assert task.params.dtype == np.float64 and task.params[0] == 1.5
    with pytest.raises(ValueError):
        task.params[0] = 0.0


def test_halfcheetah_targets_are_seeded_in_range_and_test_differs_from_train() -> None:
    a, b, c = HalfCheetahVelFamily(seed=0), HalfCheetahVelFamily(seed=0), HalfCheetahVelFamily(seed=1)
    assert [t.task_id for t in a.tasks("all")] == [t.task_id for t in b.tasks("all")]
    assert [t.task_id for t in a.tasks("all")] != [t.task_id for t in c.tasks("all")]
    targets = a.params_matrix("all")[:, 0]
    assert np.all((targets >= 0.0) & (targets <= 3.0))
    assert len(a.tasks("train")) == 30 and len(a.tasks("test")) == 20
    assert a.max_episode_steps == 200 and not a.has_success


def test_halfcheetah_resolves_ids_and_params_of_new_targets() -> None:
    family = get_family("halfcheetah_vel")
    assert family.resolve(task_id="vel_2.000").params.tolist() == [2.0]
    task = family.resolve(params=[1.25])
    assert task.task_id == "vel_1.250" and task.params.tolist() == [1.25]
    known = family.tasks("train")[3]
    assert family.resolve(params=known.params.tolist()) is known


def test_humanoid_params_are_cos_sin_of_the_angle() -> None:
    family = HumanoidDirFamily()
    for task in family.tasks("all"):
        degrees = int(task.task_id.split("_")[1])
        assert np.allclose(task.params, [math.cos(math.radians(degrees)), math.sin(math.radians(degrees))])
    assert family.resolve(task_id="dir_090").params == pytest.approx([0.0, 1.0])
    assert family.resolve(params=[0.0, -1.0]).task_id == "dir_270"
    # 359 and 1 degrees are neighbours in parameter space
    near = np.abs(family.get_task("dir_359").params - family.get_task("dir_001").params).max()
    assert near < np.abs(family.get_task("dir_001").params - family.get_task("dir_180").params).max()


def test_resolve_prefers_task_id_then_params_then_description() -> None:
    family = get_family("halfcheetah_vel")
    with pytest.raises(DescriptorError, match="expected an id and params that agree"):  # issue 17: no silent winner
        family.resolve(task_id="vel_0.500", params=[2.0])
    assert family.resolve(task_id="vel_0.500", description="ignored words").task_id == "vel_0.500"
    assert family.resolve(params=[2.0], description="ignored words").task_id == "vel_2.000"


BAD = [
    ("halfcheetah_vel", dict(params=[1.0, 2.0]), "expects 1 parameter"),
    ("halfcheetah_vel", dict(params=[float("nan")]), "finite"),
    ("halfcheetah_vel", dict(params=[float("inf")]), "finite"),
    ("halfcheetah_vel", dict(params=[3.5]), r"\[0.0, 3.0\]"),
    ("halfcheetah_vel", dict(params=[-0.1]), r"\[0.0, 3.0\]"),
    ("halfcheetah_vel", dict(task_id="vel_7.000"), r"\[0.0, 3.0\]"),
    ("halfcheetah_vel", dict(task_id="fast"), "vel_<target>"),
    ("halfcheetah_vel", dict(description="run fast"), "no text embedder"),
    ("halfcheetah_vel", dict(), "empty task descriptor"),
    ("humanoid_dir", dict(params=[1.0, 1.0]), "unit vector"),
    ("humanoid_dir", dict(params=[1.0]), "expects 2 parameter"),
    ("humanoid_dir", dict(task_id="dir_360"), "0 to 359"),
    ("metaworld_mt50", dict(task_id="open-the-fridge-v3"), "unknown task id"),
    ("metaworld_mt50", dict(params=[0.1] * 3), "expects 384"),
    ("metaworld_mt50", dict(params=[float("nan")] * 384), "finite"),
    ("metaworld_mt50", dict(params=[2.0] * 384), r"\[-1.0, 1.0\]"),
    ("metaworld_mt50", dict(description="   "), "empty task descriptor"),
    ("metaworld_mt50_phi3", dict(params=[0.0] * 384), "expects 3072"),
    ("metaworld_mt50_phi3", dict(params=[1e6] * 3072), "must lie in"),
]


@pytest.mark.parametrize("name,descriptor,message", BAD)
def test_bad_descriptors_say_what_was_expected(name: str, descriptor: dict, message: str) -> None:
    family = get_family(name)
    before = [t.task_id for t in family.tasks("all")]
    with pytest.raises(DescriptorError, match=message):
        family.resolve(**descriptor)
    assert [t.task_id for t in family.tasks("all")] == before


def test_check_task_refuses_a_task_of_another_family() -> None:
    with pytest.raises(DescriptorError, match="expects 2 parameter"):
        get_family("humanoid_dir").check_task(get_family("halfcheetah_vel").tasks()[0])
    with pytest.raises(DescriptorError, match="expected a Task"):
        get_family("halfcheetah_vel").check_task("vel_1.000")  # type: ignore[arg-type]


def test_descriptions_are_limited_where_they_are_kept() -> None:
    family = get_family("halfcheetah_vel")
    ok = "x" * MAX_DESCRIPTION_CHARS
    assert family.resolve(params=[1.2345], description=ok).description == ok
    with pytest.raises(DescriptorError, match=f"at most {MAX_DESCRIPTION_CHARS} characters"):
        family.resolve(params=[1.2345], description=ok + "x")
    assert family.resolve(task_id="vel_1.000", description=ok + "x").task_id == "vel_1.000"  # the id wins


def test_tasks_built_by_resolve_agree_with_their_ids_and_hand_built_ones_must_too() -> None:
    cheetah, humanoid = get_family("halfcheetah_vel"), get_family("humanoid_dir")
    rng = np.random.default_rng(0)
    for v in np.concatenate([rng.uniform(0.0, 3.0, 500), [0.0, 0.0005, 2.9995, 3.0]]):
        cheetah.check_task(cheetah.resolve(params=[v]))
    for a in np.concatenate([rng.uniform(0.0, 2 * np.pi, 500), np.radians([0.5, 359.5, 359.99])]):
        humanoid.check_task(humanoid.resolve(params=[np.cos(a), np.sin(a)]))
    assert cheetah.check_task(Task("vel_1.5", [1.5])).task_id == "vel_1.5"  # same target, another spelling
    for family, task in [
        (cheetah, Task("vel_1.000", [1.0006])),
        (humanoid, Task("dir_090", [1.0, 0.0])),
        (cheetah, Task("vel_custom", [1.0])),
    ]:
        with pytest.raises(DescriptorError, match=family.name):
            family.check_task(task)
    labelled = Task("custom", [1.0])  # issue 17: an id outside the family's own is the user's label
    assert cheetah.check_task(labelled) is labelled


def test_ball_tasks_spread_over_the_ball_inside_the_range_and_resolve_like_any_task() -> None:
    family = HalfCheetahVelFamily()
    spread = family.ball_tasks([1.551], 0.5, 5)
    assert [t.task_id for t in spread] == ["vel_1.051", "vel_1.301", "vel_1.551", "vel_1.801", "vel_2.050"]
    for task in spread:
        assert family.check_task(task) is task and abs(task.params[0] - 1.551) <= 0.5
    edge = family.ball_tasks([2.9], 0.5, 3)  # clipped to [0, 3]
    assert [t.params[0] for t in edge] == [2.4, 2.7, 3.0]
    with pytest.raises(DescriptorError, match="no continuous task space"):
        HumanoidDirFamily().ball_tasks([1.0, 0.0], 0.5, 3)
    with pytest.raises(DescriptorError, match="must be finite"):
        family.ball_tasks([math.nan], 0.5, 3)
