"""The bridge's input-to-command latency: a sample per answered observation, from its tick's start."""

from __future__ import annotations

from pacman_ros.robot.latency import PENDING, CommandLatency


def test_each_answered_observation_gives_one_sample_from_its_ticks_start() -> None:
    latency = CommandLatency(window=4)
    assert latency.summary() == {"input_to_command_samples": 0}
    for step in range(6):
        latency.ticked(step, since=10.0 + step)
        latency.commanded(step, now=10.0 + step + 0.001 * (step + 1))
    latency.commanded(5, now=99.0)  # a second answer to the same observation adds nothing
    summary = latency.summary()
    assert summary["input_to_command_samples"] == 4  # the window keeps the last four
    assert summary["input_to_command_max_ms"] == 6.0
    assert 3.0 <= summary["input_to_command_p50_ms"] <= 6.0


def test_an_observation_never_answered_leaves_no_sample_and_is_forgotten() -> None:
    latency = CommandLatency()
    for step in range(PENDING + 5):
        latency.ticked(step, since=float(step))
    assert len(latency.pending) == PENDING
    latency.commanded(0, now=1000.0)  # long dropped: no sample of a thousand seconds
    latency.commanded(PENDING + 4, now=PENDING + 4.002)
    assert latency.summary()["input_to_command_samples"] == 1
