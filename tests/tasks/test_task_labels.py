"""User task labels (issue 17): a parametric family takes an id it does not know, given with parameters, as the
user's label for the parameters' task; an id it knows must agree with the parameters; text tasks are unchanged."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pacman_ros.sim.env import make_env
from pacman_ros.tasks.family import MAX_LABEL_CHARS, DescriptorError
from pacman_ros.tasks.metaworld_mt50 import default_phi3_path
from pacman_ros.tasks.registry import get_family

needs_phi3 = pytest.mark.skipif(not default_phi3_path().is_file(), reason=f"no {default_phi3_path()}")

LABELLED = {  # a label, the parameters, and the family's own id for those parameters
    "halfcheetah_vel": ("my fast run", [2.25], "vel_2.250"),
    "humanoid_dir": ("north-east", [math.cos(math.pi / 4), math.sin(math.pi / 4)], "dir_045"),
}
MISMATCHED = {  # an id the family knows, and parameters of another task
    "halfcheetah_vel": ("vel_0.500", [2.0], "names target 0.500 m/s but its params say 2"),
    "humanoid_dir": ("dir_000", [0.0, 1.0], "names 0 degrees but its params point to 90.0"),
}


@pytest.mark.parametrize("name", sorted(LABELLED))
def test_an_unknown_id_with_params_is_resolved_from_them_and_keeps_the_label(name: str) -> None:
    family = get_family(name)
    label, params, own_id = LABELLED[name]
    task = family.resolve(task_id=label, params=params)
    unlabelled = family.resolve(params=params)
    assert task.task_id == label and unlabelled.task_id == own_id
    np.testing.assert_array_equal(task.params, unlabelled.params)
    assert family.check_task(task) is task  # the sim's env accepts the labelled task as it is
    with make_env(family, task, seed=0) as env:
        env.reset(seed=0)
        assert env.step(np.zeros(family.action_dim))[4]["task_id"] == label


@pytest.mark.parametrize("name", sorted(MISMATCHED))
def test_a_known_id_must_agree_with_the_params(name: str) -> None:
    family = get_family(name)
    task_id, params, reason = MISMATCHED[name]
    with pytest.raises(DescriptorError, match=reason):
        family.resolve(task_id=task_id, params=params)
    agreeing = family.get_task(task_id)
    assert family.resolve(task_id=task_id, params=agreeing.params).task_id == task_id


@pytest.mark.parametrize(
    "label",
    ["x" * (MAX_LABEL_CHARS + 1), " padded", "trailing\t", "line\nbreak", "nul\x00", "VEL_1.000", "dir_ 9", "vel_x"],
)
def test_labels_that_would_mislead_are_refused(label: str) -> None:
    family = get_family("humanoid_dir" if label.lower().startswith("dir_") else "halfcheetah_vel")
    params = [0.0, 1.0] if family.name == "humanoid_dir" else [1.0]
    with pytest.raises(DescriptorError, match=family.name):
        family.resolve(task_id=label, params=params)


def test_a_label_without_params_is_still_an_unknown_id() -> None:
    with pytest.raises(DescriptorError, match="unknown task id 'my fast run'.*labels a task only when given"):
        get_family("halfcheetah_vel").resolve(task_id="my fast run")


def test_text_tasks_keep_their_ids_and_descriptions() -> None:
    family = get_family("metaworld_mt50")
    known = family.tasks("train")[0]
    with pytest.raises(DescriptorError, match="unknown task id"):  # the sim can only run the 50 environments
        family.resolve(task_id="my-drawer", params=known.params)
    assert family.resolve(description=known.description) is known
    assert family.resolve(task_id=known.task_id, params=0.99 * known.params).task_id == known.task_id


def test_a_known_text_task_id_must_agree_with_the_params() -> None:
    family = get_family("metaworld_mt50")
    hammer = family.get_task("hammer-v3").params
    with pytest.raises(DescriptorError, match="'faucet-open-v3'.*most similar to 'hammer-v3'"):
        family.resolve(task_id="faucet-open-v3", params=hammer)
    noisy = np.clip(hammer + np.random.default_rng(0).normal(0.0, 0.005, hammer.size), -1, 1)
    assert family.resolve(task_id="hammer-v3", params=noisy).task_id == "hammer-v3"
    # Between two tasks the params' most similar task (how a new text is labelled) and their nearest one under
    # L-inf (how a parameter vector is labelled) differ here: both ids agree with them, a third does not.
    mixed = 0.6 * family.get_task("faucet-open-v3").params + 0.4 * hammer
    mixed /= np.linalg.norm(mixed)
    assert family.most_similar_task(mixed).task_id == "faucet-open-v3"
    assert family.resolve(params=mixed).task_id == "faucet-close-v3"
    for task_id in ("faucet-open-v3", "faucet-close-v3"):
        assert family.check_task(family.resolve(task_id=task_id, params=mixed)).task_id == task_id
    with pytest.raises(DescriptorError, match="'hammer-v3'.*most similar to 'faucet-open-v3'"):
        family.resolve(task_id="hammer-v3", params=mixed)


@pytest.mark.parametrize("name", ["metaworld_mt50", pytest.param("metaworld_mt50_phi3", marks=needs_phi3)])
def test_every_text_task_agrees_with_its_own_params(name: str) -> None:
    family = get_family(name)
    for task in family.tasks("all"):
        assert family.resolve(task_id=task.task_id, params=task.params) is task
        assert family.check_task(task) is task
