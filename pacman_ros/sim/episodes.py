"""The sim node's episodes without ROS: which member may act, what one action does, how faults end episodes.

``SimEpisodes`` owns the environment and the running episode. The node (sim_bridge/node.py) decides
when to step (its clocks; the real-time hold and watchdog are realtime.py) and turns what happens here
into ROS messages through an ``EpisodeSink``; everything that decides an episode's fate is here, where a
test can drive it without DDS.

Faults never end the process: a NaN or inf in an action or in the state, a simulator error or a fault
the environment reports (``info["fault"]``: MuJoCo caught an unstable state) ends the episode with
the reason, its result is reported, and a new episode starts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import Protocol

import numpy as np

from pacman_ros.sim.env import TaskEnv
from pacman_ros.tasks.family import DescriptorError, Task


@dataclass(frozen=True)
class EpisodeOutcome:
    """How an episode ended, as /pacman/episode reports it."""

    episode: int  # its number, as its observations carry it
    task_id: str
    member: int  # the member whose action was applied last (-1: none, or the safe action)
    episode_return: float
    success: bool
    length: int


class StepOutcome(Enum):
    """What ``SimEpisodes.apply`` did with an action."""

    STEPPED = "stepped"  # the env stepped (the episode may have ended and a new one started)
    REFUSED = "refused"  # wrong size: ignored, nothing changed
    BAD_ACTION = "bad action"  # NaN or inf: the episode ended with a fault (never hold such an action)
    FAULT = "fault"  # the simulator failed or went non-finite: the episode ended with a fault


class EpisodeSink(Protocol):
    """Where the episodes' events go (the sim node publishes and logs them)."""

    def observation(self, obs: np.ndarray, reward: float, terminated: bool, truncated: bool, success: bool) -> None:
        """The state of the running episode at its current step (``SimEpisodes.episode`` and ``.step``)."""

    def stepped(self) -> None:
        """An env step was taken (after its observation, before an episode end it caused)."""

    def result(self, outcome: EpisodeOutcome) -> None:
        """An episode ended."""

    def fault(self, reason: str) -> None:
        """Something went wrong; the reason is one line."""

    def info(self, message: str) -> None:
        """A normal event worth a log line."""

    def refusal(self, message: str) -> None:
        """An input that was ignored (logged, throttled by the node)."""


class SimEpisodes:
    """The running episode of one environment, stepped by the selected member's actions."""

    def __init__(self, env: TaskEnv, sink: EpisodeSink) -> None:
        self.env = env
        self.family = env.family
        self.sink = sink
        space = env.action_space
        self.action_low = np.asarray(space.low, dtype=np.float64)  # type: ignore[attr-defined]
        self.action_high = np.asarray(space.high, dtype=np.float64)  # type: ignore[attr-defined]
        self.safe_action = np.clip(np.zeros_like(self.action_low), self.action_low, self.action_high)
        self.episode = -1
        self.step = 0
        self.obs = np.zeros(0)
        self.last_reward, self.last_success = 0.0, False  # of the step that led to obs (a resend repeats them)
        self.episode_return = 0.0
        self.episode_success = False
        self.last_member = -1
        self.episode_task_id = ""  # what the episode reports; a switch needing a reset ends it under the old task
        self.gate: int | None = None  # the selected member; None until the first selection
        # Counters (what the node's status reports).
        self.steps = 0
        self.refused = 0
        self.faults = 0
        self.last_fault = ""
        self.episodes_done = 0
        self.last_result: EpisodeOutcome | None = None

    def member_ok(self, member: int) -> bool:
        """Only the selected member acts; before the first selection nobody does (the task is not known yet)."""
        return member == self.gate

    def answers(self, episode: int, step: int, member: int) -> bool:
        """Lock-step: an action counts only if the selected member sent it for the current episode and step."""
        return episode == self.episode and step == self.step and self.member_ok(member)

    def resend(self) -> None:
        """The current state again, as it was sent (a policy that started late, or missed it, gets it)."""
        self.sink.observation(self.obs, self.last_reward, False, False, self.last_success)

    def take_selection(self, member: int, task_id: str, params: np.ndarray, sequence: int) -> None:
        """Switch task and acting member together; the new member answers the current step."""
        previous = self.gate
        self.gate = member
        task: Task
        try:
            task = self.family.resolve(task_id=task_id, params=params if params.size else None)
        except DescriptorError as err:
            self.fault(
                f"selection {sequence} names no task of {self.family.name}: {err}; keeping task {self.env.task.task_id}"
            )
            task = self.env.task
        self.sink.info(
            f"selection {sequence}: member {previous} -> {self.gate}, task {task.task_id}, "
            f"at episode {self.episode} step {self.step}"
        )
        if task.task_id != self.env.task.task_id or not np.array_equal(task.params, self.env.task.params):
            if self.env.set_task(task):
                self.end_episode(f"task changed to {task.task_id}", fault=False)
                self.start_episode()
                return
            self.episode_task_id = task.task_id  # a live switch: the episode goes on under the new task
        self.resend()

    def apply(self, action: np.ndarray, member: int) -> StepOutcome:
        """One env step with a member's action (clipped), or the end of the episode on a fault."""
        if action.shape != self.action_low.shape:
            self.refused += 1
            self.sink.refusal(
                f"refused an action of size {action.size} from member {member}: expected {self.action_low.size}"
            )
            return StepOutcome.REFUSED
        if not np.all(np.isfinite(action)):
            self.fault(f"non-finite action from member {member} at episode {self.episode} step {self.step}")
            self.restart("non-finite action")
            return StepOutcome.BAD_ACTION
        try:
            obs, reward, terminated, truncated, info = self.env.step(np.clip(action, self.action_low, self.action_high))
        except Exception as err:  # a simulator error ends the episode, not the process
            self.fault(f"env step failed at episode {self.episode} step {self.step}: {type(err).__name__}: {err}")
            self.restart("simulator error")
            return StepOutcome.FAULT
        self.last_member = member
        reward = float(reward)
        if not (np.all(np.isfinite(obs)) and math.isfinite(reward)):
            self.fault(f"non-finite state or reward at episode {self.episode} step {self.step + 1}")
            self.restart("non-finite state")
            return StepOutcome.FAULT
        self.step += 1
        self.steps += 1
        self.obs, self.last_reward, self.last_success = obs, reward, bool(info.get("success", False))
        self.episode_return += reward
        if "fault" in info:  # the simulator caught a bad state (and truncated the episode): say why it ended
            self.fault(f"simulator fault at episode {self.episode} step {self.step}: {info['fault']}")
        self.episode_success = self.episode_success or self.last_success
        self.sink.observation(obs, reward, bool(terminated), bool(truncated), self.last_success)
        self.sink.stepped()
        if terminated or truncated:
            self.report_result()
            self.start_episode()
        return StepOutcome.STEPPED

    def fault(self, reason: str) -> None:
        self.faults += 1
        self.last_fault = reason
        self.sink.fault(reason)

    def restart(self, reason: str, fault: bool = True) -> None:
        """End the running episode early (a fault, a reset request) and start the next one."""
        self.end_episode(reason, fault=fault)
        self.start_episode()

    def start_episode(self) -> None:
        obs, _ = self.env.reset()
        self.episode += 1
        self.step = 0
        self.obs, self.last_reward, self.last_success = obs, 0.0, False
        self.episode_return = 0.0
        self.episode_success = False
        self.last_member = -1
        self.episode_task_id = self.env.task.task_id
        self.resend()

    def end_episode(self, reason: str, fault: bool = True) -> None:
        """End the running episode early: its last state goes out marked truncated, then its result."""
        if self.step == 0 and not fault:
            return  # nothing was played: no result to report
        self.sink.info(f"episode {self.episode} ended at step {self.step}: {reason}")
        self.sink.observation(self.obs, 0.0, False, True, False)
        self.report_result()

    def report_result(self) -> None:
        outcome = EpisodeOutcome(
            episode=self.episode,
            task_id=self.episode_task_id,
            member=self.last_member,
            episode_return=self.episode_return,
            success=self.episode_success,
            length=self.step,
        )
        self.sink.result(outcome)
        self.episodes_done += 1
        self.last_result = outcome
