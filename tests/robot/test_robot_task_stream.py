"""A joystick or a planner as the task source, without ROS: Twist, TwistStamped and Joy messages to task
parameters by a field mapping, and a member choice with hysteresis and a dwell that a noisy 50 Hz stream back
and forth across a ball's boundary does not flip at every message."""

from __future__ import annotations

import math
from types import SimpleNamespace as NS

import numpy as np
import pytest

from pacman_ros.committee.cover import pairwise_distance
from pacman_ros.robot.layout import LayoutError, MissingValueError, SampleError
from pacman_ros.robot.task_stream import StickySelector, parse_task_source


def twist(vx: float = 0.0, vy: float = 0.0, wz: float = 0.0) -> NS:
    return NS(linear=NS(x=vx, y=vy, z=0.0), angular=NS(x=0.0, y=0.0, z=wz))


def test_a_twist_gives_the_task_parameters_by_its_fields() -> None:
    source = parse_task_source({"params": ["linear.x", "linear.y", "angular.z"], "scale": [1.0, 1.0, 0.5],
                                "lower": [-1.0, -0.5, -1.0], "upper": [2.0, 0.5, 1.0]}, param_dim=3)  # fmt: skip
    assert source.topic == "cmd_vel" and source.size == 3
    np.testing.assert_allclose(source.params(twist(1.5, 0.2, -0.8)), [1.5, 0.2, -0.4])
    np.testing.assert_allclose(source.params(twist(3.0, -1.0, 4.0)), [2.0, -0.5, 1.0])  # within lower..upper
    stamped = parse_task_source({"type": "twist_stamped", "params": ["linear.x"]}, param_dim=1)
    np.testing.assert_allclose(stamped.params(NS(twist=twist(0.7))), [0.7])
    with pytest.raises(SampleError, match="^a task value is not finite"):
        source.params(twist(math.nan))


def test_a_joystick_gives_them_by_its_axes() -> None:
    source = parse_task_source({"type": "joy", "axes": [1, 3], "scale": [2.0, -1.0], "offset": [0.5, 0.0]}, 2)
    assert source.topic == "joy"
    np.testing.assert_allclose(source.params(NS(axes=[0.0, 0.5, 0.0, 0.25], buttons=[])), [1.5, -0.25])
    with pytest.raises(MissingValueError, match="^the Joy has 2 axes, no axis 3$"):
        source.params(NS(axes=[0.0, 1.0], buttons=[]))


@pytest.mark.parametrize(
    ("spec", "param_dim", "refusal"),
    [
        ({"params": ["linear.x"]}, 3, r"task_source.params gives 1 values, but the committee's family has 3 task"),
        ({"params": ["linear.w"]}, 1, r"task_source.params: a Twist has no field linear.w"),
        ({"type": "joy", "params": ["linear.x"]}, 1, r"task_source.params: a joy source names axes"),
        ({"type": "joy", "axes": [-1]}, 1, r"task_source.axes: expected the Joy axes' indices"),
        ({"axes": [1]}, 1, r"task_source.axes: a twist source names fields"),
        ({"type": "pose"}, 1, r"task_source.type is 'pose'"),
        ({"params": ["linear.x"]}, 0, r"task_source: the committee's family has no task parameters"),
        ({"params": ["linear.x"], "lower": 1.0, "upper": 0.0}, 1, r"task_source.lower is above task_source.upper"),
    ],
)
def test_a_bad_task_source_is_refused_naming_the_key(spec: dict, param_dim: int, refusal: str) -> None:
    with pytest.raises(LayoutError, match=refusal):
        parse_task_source(spec, param_dim)


REPS = np.array([[0.5], [1.5]])  # two members on a line; epsilon 0.5: the balls meet at 1.0
EPSILON, RATE = 0.5, 50.0


def stream(seconds: float, seed: int) -> list[tuple[float, float]]:
    """A velocity command from 0.7 back and forth across 1.0 (at 2, 6, 10 and 14 s), with a joystick's noise."""
    rng = np.random.default_rng(seed)
    times = np.arange(0.0, seconds, 1.0 / RATE)
    return [(t, 1.0 - 0.3 * math.cos(2 * math.pi * t / 8.0) + rng.normal(0.0, 0.05)) for t in times]


def test_a_noisy_stream_across_a_ball_boundary_switches_once_per_crossing() -> None:
    source = parse_task_source({"params": ["linear.x"]}, param_dim=1)
    sticky = StickySelector(EPSILON, hysteresis=0.1, dwell_s=0.3)
    members, plain, seen = [], [], []
    for t, vx in stream(16.0, seed=11):
        params = source.params(twist(vx))
        seen.append(params[0])
        distances = pairwise_distance(params[None, :], REPS, "linf")[0]  # the cover's own distance
        members.append(sticky.choose(distances, t))
        plain.append(int(np.argmin(distances)))
    plain_switches = sum(a != b for a, b in zip(plain, plain[1:]))
    assert plain_switches > 30  # the nearest member flips with the noise at every crossing
    assert sticky.switches == 4 and sum(a != b for a, b in zip(members, members[1:])) == 4  # one per crossing
    np.testing.assert_array_equal(seen, [vx for _, vx in stream(16.0, seed=11)])  # the task follows every message


def test_a_switch_waits_for_the_dwell_and_a_short_excursion_does_not_switch() -> None:
    selector = StickySelector(EPSILON, hysteresis=0.1, dwell_s=0.3)
    d = lambda x: np.abs(REPS[:, 0] - x)  # noqa: E731
    assert selector.choose(d(0.6), 0.0) == 0  # the first choice is at once
    assert selector.choose(d(1.05), 0.02) == 0  # past the boundary, within the hysteresis: kept
    for k in range(10):  # out of the band for 0.18 s: not long enough
        assert selector.choose(d(1.2), 1.0 + 0.02 * k) == 0
    assert selector.choose(d(0.9), 1.2) == 0 and selector.switches == 0
    times = [2.0 + 0.02 * k for k in range(20)]
    chosen = [selector.choose(d(1.2), t) for t in times]
    first = times[chosen.index(1)]
    assert first == pytest.approx(2.3) and selector.switches == 1  # dwell_s after the first message out of the band


def test_overlapping_balls_keep_the_current_member() -> None:
    selector = StickySelector(0.5)
    reps = np.array([0.5, 1.0])
    assert selector.choose(np.abs(reps - 0.4), 0.0) == 0
    assert selector.choose(np.abs(reps - 0.95), 0.1) == 0  # member 1 is nearer, but 0.95 is in member 0's ball
    assert selector.choose(np.abs(reps - 1.2), 0.2) == 1  # out of it: with no dwell, at once
    selector.reset()
    assert selector.choose(np.abs(reps - 0.45), 0.3) == 0 and selector.member == 0


@pytest.mark.parametrize(
    ("args", "refusal"),
    [((0.0,), "epsilon is 0.0"), ((0.5, -0.1), "hysteresis is -0.1"), ((0.5, 0.0, math.nan), "dwell_s is nan")],
)
def test_bad_selector_settings_are_refused(args: tuple, refusal: str) -> None:
    with pytest.raises(LayoutError, match=refusal):
        StickySelector(*args)
