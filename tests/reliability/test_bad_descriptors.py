"""Bad task descriptors, generated: every one is refused with a reason, and nothing it touches changes.

Three doors a descriptor goes through on its way to the robot: the family's ``resolve`` (the selector
and the sim turn a TaskDescriptor into a Task), the manifest's ``select`` (the selector picks a member)
and the env's ``set_task`` (the sim switches the running task). Generated inputs are what the wire can
carry (any string, any float64 array) plus Python-level garbage at the two functions that take arrays.
"""

from __future__ import annotations

import math
import re
import tracemalloc
from collections.abc import Callable, Iterator

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pacman_ros.committee.cover import evaluate_cover, select_member
from pacman_ros.committee.manifest import Manifest, TaskEntry, manifest_from_cover
from pacman_ros.sim.env import TaskEnv, make_env
from pacman_ros.tasks.family import DescriptorError, Task, TaskFamily
from pacman_ros.tasks.registry import get_family

RELIABLE = settings.get_profile("reliability")
NON_FINITE = [math.nan, math.inf, -math.inf]
ONE_MB = 1_000_000

# Ids that look almost right: each must be refused, never guessed at.
NEAR_MISS_IDS = {
    "halfcheetah_vel": [
        "vel_3.001",
        "vel_-0.5",
        "vel_1e3",
        "vel_nan",
        "vel_inf",
        "vel_",
        "vel_1.",
        "vel_.5",
        "VEL_1.000",
        " vel_1.000",
        "vel_1.000 ",
        "vel_1,5",
        "vel_" + "9" * 400,
        "vel_1.000\x00",
        "dir_090",
        "drawer-open-v3",
    ],
    "humanoid_dir": [
        "dir_360",
        "dir_-1",
        "dir_1000",
        "dir_90.5",
        "dir_",
        "DIR_090",
        "dir_ 90",
        "dir_0900",
        "dir_090 ",
        "dir_090\x00",
        "vel_1.000",
        "drawer-open-v3",
    ],
    "metaworld_mt50": [
        "drawer-open-v2",
        "Drawer-Open-v3",
        "drawer-open-v3 ",
        "drawer-open",
        "drawer_open_v3",
        "drawer-open-v3\x00",
        "../../etc/passwd",
        "vel_1.000",
        "dir_090",
    ],
}
NEAR_MISS_IDS["metaworld_mt50_phi3"] = NEAR_MISS_IDS["metaworld_mt50"]
ID_PREFIX = {"halfcheetah_vel": "vel_", "humanoid_dir": "dir_"}  # families whose ids are open-ended numbers
NO_EMBEDDER = ["halfcheetah_vel", "humanoid_dir"]


# -- strategies --------------------------------------------------------------------------------------
def bad_params(family: TaskFamily) -> st.SearchStrategy[np.ndarray]:
    """Non-empty float64 vectors the family must refuse: wrong length, NaN/inf, out of range, not a direction."""
    d = family.param_dim
    base = family.tasks("train")[0].params
    low = -math.inf if family.param_low is None else family.param_low
    high = math.inf if family.param_high is None else family.param_high

    def with_value(index_value: tuple[int, float]) -> np.ndarray:
        out = base.copy()
        out[index_value[0]] = index_value[1]
        return out

    index = st.integers(0, d - 1)
    wrong_length = (
        (st.integers(1, d + 8) | st.just(2 * d))
        .filter(lambda n: n != d)
        .flatmap(lambda n: arrays(np.float64, n, elements=st.floats(-2.0, 2.0), fill=st.just(0.5)))
    )
    very_long = st.sampled_from([10 * d + 1, 100_000]).map(lambda n: np.full(n, 0.5))
    non_finite = st.tuples(index, st.sampled_from(NON_FINITE)).map(with_value)
    # Bounds one part in a million past the range, not exclude_min/max: next to 0.0 those are subnormal, which
    # flush to zero once a SAC learner in the same process has turned on torch's flush_denormal.
    beyond = (
        st.floats(min_value=high + 1e-6 * max(1.0, abs(high)))
        | st.floats(max_value=low - 1e-6 * max(1.0, abs(low)))
        | st.sampled_from([1e300, -1e300, np.finfo(np.float64).max, -np.finfo(np.float64).max])
    )
    out_of_range = st.tuples(index, beyond).map(with_value)
    choices = [wrong_length, very_long, non_finite, out_of_range]
    if family.name == "humanoid_dir":  # in range, but not (cos a, sin a)
        choices.append(
            arrays(np.float64, 2, elements=st.floats(-1.0, 1.0)).filter(
                lambda v: abs(float(np.linalg.norm(v)) - 1.0) > 2e-3
            )
        )
    return st.one_of(choices)


def bad_ids(family: TaskFamily) -> st.SearchStrategy[str]:
    """Non-empty ids that name no task of the family."""
    known = {t.task_id for t in family.tasks("all")}
    prefix = ID_PREFIX.get(family.name)
    free = st.text(min_size=1, max_size=80).filter(
        lambda s: s not in known and not (prefix is not None and s.startswith(prefix))
    )
    return st.sampled_from(NEAR_MISS_IDS[family.name]) | free


def bad_descriptors(family: TaskFamily) -> st.SearchStrategy[dict]:
    """Whole descriptors (task_id, params, description) that must be refused, mixing garbage in every field.

    The fields are read by priority, so: a bad id refuses whatever follows it; with no id, bad params refuse
    whatever text follows them; with neither, text is refused where the family has no embedder, and blank
    text everywhere (new text for a text family is a real task: that path embeds and is not tested here).
    In a family that labels tasks, an id it does not know with valid params is the user's label, not a
    refusal (tests/tasks/test_task_labels.py), so there a bad id comes with no params or bad ones.
    """
    anything_params = st.none() | st.just([]) | bad_params(family)
    if not family.labels_tasks:
        anything_params |= st.just(family.tasks("train")[0].params)
    any_text = st.text(max_size=40) | st.sampled_from(["", " ", "\x00", "x" * 10_000])
    no_params = st.none() | st.just([]) | st.just(np.zeros(0))
    blank = st.sampled_from(["", " ", "\t\n ", "\u3000"])
    text_only = any_text.filter(str.strip) if family.name in NO_EMBEDDER else blank
    return st.one_of(
        st.fixed_dictionaries({"task_id": bad_ids(family), "params": anything_params, "description": any_text}),
        st.fixed_dictionaries({"task_id": st.just(""), "params": bad_params(family), "description": any_text}),
        st.fixed_dictionaries({"task_id": st.just(""), "params": no_params, "description": blank | text_only}),
    )


# -- helpers -----------------------------------------------------------------------------------------
def family_state(family: TaskFamily) -> tuple:
    """Everything a descriptor could disturb in a (shared, cached) family."""
    tasks = [(t.task_id, t.params.tobytes(), t.description) for t in family.tasks("all")]
    return tasks, family.param_dim, family.param_low, family.param_high


def assert_reason(err: BaseException, *names: str) -> None:
    """A refusal says what was expected and names what it is about."""
    message = str(err)
    assert re.search(r"\b(expected|expects|must)\b", message), f"no expectation in: {message[:300]}"
    for name in names:
        assert name in message, f"{name!r} not named in: {message[:300]}"


# -- TaskFamily.resolve -----------------------------------------------------------------------------
def test_generated_bad_descriptors_are_refused_with_a_reason(family: TaskFamily, no_text_model: None) -> None:
    before = family_state(family)

    @RELIABLE
    @given(descriptor=bad_descriptors(family))
    def check(descriptor: dict) -> None:
        with pytest.raises(DescriptorError) as caught:
            family.resolve(**descriptor)
        assert_reason(caught.value, family.name)

    check()
    assert family_state(family) == before


def test_a_valid_id_with_garbage_params_is_refused(family: TaskFamily, no_text_model: None) -> None:
    """An id given with parameters must agree with them (issue 17), so garbage params refuse even a valid id;
    with no params, the id's own task (a description never changes it)."""
    known = family.tasks("train")[1]
    before = family_state(family)

    @RELIABLE
    @given(params=bad_params(family), description=st.text(max_size=40))
    def check(params: np.ndarray, description: str) -> None:
        with pytest.raises(DescriptorError) as caught:
            family.resolve(task_id=known.task_id, params=params, description=description)
        assert_reason(caught.value, family.name)
        task = family.resolve(task_id=known.task_id, description=description)
        assert task.task_id == known.task_id
        np.testing.assert_array_equal(task.params, known.params)

    check()
    assert family_state(family) == before


def test_very_long_text_is_refused_where_the_family_has_no_embedder(no_text_model: None) -> None:
    for name in NO_EMBEDDER:
        with pytest.raises(DescriptorError) as caught:
            get_family(name).resolve(description="walk " * (ONE_MB // 5))
        assert_reason(caught.value, name)
        assert "no text embedder" in str(caught.value)


NEW_PARAMS = {  # valid parameters of no known task: resolve() builds a new Task that keeps the description
    "halfcheetah_vel": [1.2345],
    "humanoid_dir": [math.cos(0.3), math.sin(0.3)],
    "metaworld_mt50": 0.99 * get_family("metaworld_mt50").tasks()[0].params,
}


@pytest.mark.parametrize(
    "name, with_params",
    [
        ("halfcheetah_vel", True),
        ("humanoid_dir", True),
        ("metaworld_mt50", True),
        ("metaworld_mt50", False),
    ],
)
def test_a_one_megabyte_description_is_refused_before_embedding(
    name: str, with_params: bool, no_text_model: None
) -> None:
    family = get_family(name)
    descriptor: dict = {"description": "x" * ONE_MB}
    if with_params:
        descriptor["params"] = NEW_PARAMS[name]
    with pytest.raises(DescriptorError) as caught:
        family.resolve(**descriptor)
    assert_reason(caught.value, family.name)


def test_the_reason_for_a_huge_unknown_id_stays_small(family: TaskFamily) -> None:
    with pytest.raises(DescriptorError) as caught:
        family.resolve(task_id="#" * ONE_MB)
    assert len(str(caught.value)) < 2_000


RAGGED = [[1.0], [0.0, 1.0]]  # not possible from a ROS float64[] field; possible from a Python caller


def test_ragged_params_get_a_descriptor_error() -> None:
    with pytest.raises(DescriptorError, match="expects 2 parameter"):
        get_family("humanoid_dir").resolve(params=RAGGED)


def test_ragged_theta_gets_the_usual_reason() -> None:
    with pytest.raises(ValueError, match="vector of length 2"):
        select_member(RAGGED, get_family("humanoid_dir").params_matrix()[:3], 0.5)  # type: ignore[arg-type]


def test_a_flood_of_bad_descriptors_is_refused_and_holds_no_memory(family: TaskFamily, no_text_model: None) -> None:
    """Every one of a flood of bad descriptors is refused and none is kept (how fast is a figure, not a check)."""
    d = family.param_dim
    flood = [
        {"task_id": "no-such-task"},
        {"params": np.full(d + 1, 0.5)},
        {"params": np.full(d, math.nan)},
        {"params": np.full(d, 1e300)},
        {"description": "   "},
    ]
    n = 5_000

    def refuse_all() -> int:
        refused = 0
        for i in range(n):
            try:
                family.resolve(**flood[i % len(flood)])
            except DescriptorError:
                refused += 1
        return refused

    assert refuse_all() == n  # (also the warm-up: first-use allocations are not a leak)
    tracemalloc.start()
    start_mem = tracemalloc.get_traced_memory()[0]
    assert refuse_all() == n
    grown = tracemalloc.get_traced_memory()[0] - start_mem
    tracemalloc.stop()
    assert grown < 256 * 1024, f"memory grew by {grown} bytes over {n} refusals"


# -- Manifest.select / select_member -----------------------------------------------------------------
def family_manifest(family: TaskFamily) -> Manifest:
    """A small committee over the family's training tasks: three representatives, every task listed."""
    params = family.params_matrix("train")
    tasks = [TaskEntry(t.task_id, t.params, "train") for t in family.tasks("train")]
    cover = evaluate_cover(params, params[[0, 1, 2]], epsilon=0.5)
    return manifest_from_cover(cover, family.name, tasks, "manual", 0)


def bad_thetas(d: int) -> st.SearchStrategy[object]:
    """What select() may be handed: wrong shapes, non-finite values and things that are not numbers at all."""
    wrong_length = (
        st.integers(0, 2 * d + 2)
        .filter(lambda n: n != d)
        .flatmap(lambda n: arrays(np.float64, n, elements=st.floats(-2.0, 2.0)))
    )
    wrong_rank = st.sampled_from([np.zeros(()), np.zeros((1, d)), np.zeros((d, 1)), np.zeros((2, d))])
    non_finite = st.tuples(st.integers(0, d - 1), st.sampled_from(NON_FINITE)).map(
        lambda iv: np.where(np.arange(d) == iv[0], iv[1], 0.0)
    )
    not_numbers = st.sampled_from(
        [
            None,
            "abc",
            "0.5",
            {"theta": [0.5]},
            ["0.5"] * d,
            [None] * d,
            np.zeros(d, dtype=bool),
            np.zeros(d, dtype=complex),
            np.array([object()] * d, dtype=object),
            b"\x00" * 8,
        ]
    )
    return st.one_of(wrong_length, wrong_rank, non_finite, not_numbers)


def test_generated_bad_thetas_are_refused_and_the_selection_stays(family: TaskFamily) -> None:
    manifest = family_manifest(family)
    d = family.param_dim
    reps_before = manifest.representatives.copy()
    good = family.tasks("test")[0].params
    baseline = manifest.select(good)

    @RELIABLE
    @given(theta=bad_thetas(d))
    def check(theta: object) -> None:
        with pytest.raises(ValueError) as caught:
            manifest.select(theta)  # type: ignore[arg-type]
        message = str(caught.value)
        assert f"length {d}" in message or "finite" in message, message
        assert manifest.select(good) == baseline

    check()
    np.testing.assert_array_equal(manifest.representatives, reps_before)


@pytest.mark.parametrize("norm", ["linf", "l2"])
def test_huge_but_finite_thetas_are_out_of_cover_not_a_crash(norm: str) -> None:
    """select() maps, the family's range check refuses: a far-away theta is reported as not covered."""
    reps = get_family("humanoid_dir").params_matrix()[:3]
    for value in (1e300, -1e300, np.finfo(np.float64).max):
        with np.errstate(over="ignore"):  # (1e300)^2 overflows to inf under L2: still a distance
            selection = select_member(np.full(2, value), reps, 0.5, norm)  # type: ignore[arg-type]
        assert 0 <= selection.member < 3 and not selection.covered and selection.distance > 0.5


# -- TaskEnv.set_task --------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def live_env(sim_family_name: str, start_episode: Callable[[str, int, int], TaskEnv]) -> Iterator[TaskEnv]:
    """A running episode four steps in, shared by the examples of one family (they must not disturb it)."""
    env = start_episode(sim_family_name, 3, 4)
    yield env
    env.close()


# Per simulated family: bad tasks the twin test feeds to one of two identical envs.
BAD_TASKS = {
    "halfcheetah_vel": [Task("vel_1.000", [math.nan]), Task("vel_9.000", [9.0]), Task("vel_1.000", [1.0, 1.0])],
    "humanoid_dir": [Task("dir_090", [0.0, 2.0]), Task("dir_090", [math.inf, 0.0]), Task("dir_090", [0.5, 0.5])],
    "metaworld_mt50": [
        Task("reach-v2", np.zeros(384)),
        Task("reach-v3", np.full(384, 2.0)),
        Task("reach-v3", np.zeros(383)),
    ],
}


def bad_tasks(family: TaskFamily) -> st.SearchStrategy[object]:
    """Tasks with bad params, tasks of other families, unknown Meta-World ids and things that are not tasks."""
    with_bad_params = st.tuples(st.sampled_from(["", family.tasks()[0].task_id, "x"]), bad_params(family)).map(
        lambda ip: Task(ip[0], ip[1])
    )
    others = [get_family(n).tasks()[0] for n in BAD_TASKS if n != family.name]
    not_tasks = [None, family.tasks()[0].task_id, {"task_id": family.tasks()[0].task_id}, family.tasks()[0].params]
    choices = [with_bad_params, st.sampled_from(others + not_tasks)]
    if family.name == "metaworld_mt50":  # the simulator runs only the 50 real environments
        choices.append(bad_ids(family).map(lambda i: Task(i, family.tasks()[0].params)))
    return st.one_of(choices)


def env_state(env: TaskEnv) -> tuple:
    data = env.unwrapped.data
    rng = env.unwrapped.np_random.bit_generator.state
    return (
        env.task,
        env.elapsed_steps,
        id(env.unwrapped),
        data.time,
        data.qpos.tobytes(),
        data.qvel.tobytes(),
        data.ctrl.tobytes(),
        repr(rng),
    )


def test_generated_bad_tasks_are_refused_and_the_running_episode_is_untouched(live_env: TaskEnv) -> None:
    family = live_env.family
    before = env_state(live_env)

    @RELIABLE
    @given(task=bad_tasks(family))
    def check(task: object) -> None:
        with pytest.raises(DescriptorError) as caught:
            live_env.set_task(task)  # type: ignore[arg-type]
        assert_reason(caught.value, family.name)
        assert env_state(live_env) == before

    check()


def test_after_bad_tasks_the_env_steps_exactly_like_one_that_never_saw_them(sim_family_name: str) -> None:
    """The next steps and the next reset (goal sampling included) are bit-identical to an untouched twin."""
    probed, twin = make_env(sim_family_name, seed=11), make_env(sim_family_name, seed=11)
    rng = np.random.default_rng(0)
    actions = [rng.uniform(probed.action_space.low, probed.action_space.high) for _ in range(12)]
    for env in (probed, twin):
        env.reset()
        for a in actions[:4]:
            env.step(a)
    running = probed.task
    for bad in BAD_TASKS[sim_family_name] + [None, running.task_id]:
        with pytest.raises(DescriptorError):
            probed.set_task(bad)  # type: ignore[arg-type]
    assert probed.task is running and probed.elapsed_steps == twin.elapsed_steps == 4
    for a in actions[4:]:
        got, want = probed.step(a), twin.step(a)
        np.testing.assert_array_equal(got[0], want[0])
        assert got[1:4] == want[1:4] and got[4]["task_id"] == want[4]["task_id"]
    np.testing.assert_array_equal(probed.reset()[0], twin.reset()[0])
    # and the env is not wedged: a valid switch still works
    other = probed.family.tasks()[1]
    probed.set_task(other)
    assert probed.task is other
    probed.close()
    twin.close()


@pytest.mark.parametrize(
    "name, task",
    [
        ("halfcheetah_vel", Task("vel_1.000", [2.5])),
        ("humanoid_dir", Task("dir_000", [0.0, 1.0])),
    ],
)
def test_a_task_whose_id_and_params_disagree_is_refused(name: str, task: Task) -> None:
    env = make_env(name, seed=0)
    try:
        with pytest.raises(DescriptorError):
            env.set_task(task)
    finally:
        env.close()
