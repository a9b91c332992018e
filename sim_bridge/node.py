"""pacman-sim: one MuJoCo environment of a task family, driven over ROS.

Publishes /sim/observation, /joint_states, /pacman/episode and, latched, /sim/task (the selection it
follows, from which a restarted selector resumes: nodes/sim_status.py); takes actions from /pacman/action
and the task from /pacman/selection; offers ~/reset. Two clocks (parameter ``mode``):

- ``lockstep``: one env step per Action that answers the current (episode, step). If none comes within
  ``resend_after``, the observation is sent again, then after twice as long each time
  (``pacman_ros.sim.resend``: a lost packet costs milliseconds, not the timeout); after
  ``action_timeout`` the wait is counted and logged (a policy that started late gets it too). The sim
  publishes /clock, its simulated time (env steps times the env's control step); with ``use_sim_time:
  true`` its stamps, and every node's that sets it too, are that time (nodes/sim_time.py).
- ``realtime``: a step every 1/``rate_hz`` seconds with the last action held (zero-order hold, also
  across a member switch until the new member's first action); when no action has come for
  ``watchdog_timeout`` the safe action (zeros, clipped to the action space) is applied and reported
  (log and /diagnostics) until actions come back. Simulated time follows the wall clock: a tick that
  comes late (the process was not scheduled in time, common on a loaded machine) is made up at once,
  up to ``MAX_CATCH_UP_S`` behind; a longer stall drops its ticks and counts them (``skipped_ticks``).
  An observation still unanswered ``resend_after`` into its tick is sent once more, so a lost packet
  costs a resend, not the tick's fresh action. Stamps are wall time; ``use_sim_time: true`` is refused
  (there is no /clock: simulated time follows the wall clock).

Why the task comes from /pacman/selection and not /pacman/task: the selection carries the task the
selector resolved (its id and parameters) together with the member that serves it, so the sim
switches the task and the member it takes actions from at the same control step. Actions from any
other member, or from any member before the first selection, are ignored.

Actions are clipped to the action space. The episodes themselves (who may act, what an action does,
how a fault ends an episode) are ``pacman_ros.sim.episodes.SimEpisodes``, and the real-time hold and
watchdog ``pacman_ros.sim.realtime.ActionHold``, both without ROS; this node adds the clocks and the
messages: each fault and watchdog change is logged and put on /diagnostics.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field

import numpy as np
from builtin_interfaces.msg import Time
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from pacman_msgs.msg import Action, CommitteeSelection, EpisodeResult, Observation
from pacman_ros.committee.control_period import rate_problem
from pacman_ros.nodes.diagnostics import OK, WARN, Diagnostics
from pacman_ros.nodes.graph_parts import ROLE_KEY, WORLD
from pacman_ros.nodes.hot_path import HotLoop
from pacman_ros.nodes.names import SIM
from pacman_ros.nodes.parameters import accept, declare, refuse
from pacman_ros.nodes.qos import (
    ACTION_TOPIC,
    EPISODE_TOPIC,
    JOINT_STATES_TOPIC,
    NEWEST,
    OBSERVATION_TOPIC,
    SELECTION_TOPIC,
    SIM_TASK_TOPIC,
    create_graph_publisher,
)
from pacman_ros.nodes.runner import ConfigurationError, run_node
from pacman_ros.nodes.sim_reset import reset_answer
from pacman_ros.nodes.sim_status import sim_task_message
from pacman_ros.nodes.sim_time import USE_SIM_TIME, SimClock, steady_timer, uses_sim_time
from pacman_ros.nodes.wire import from_wire, stamp_now, to_wire
from pacman_ros.sim.env import make_env
from pacman_ros.sim.episodes import EpisodeOutcome, SimEpisodes
from pacman_ros.sim.realtime import ActionHold, WatchdogChange
from pacman_ros.sim.resend import AnswerTime, Due, ResendSchedule
from pacman_ros.tasks.family import DescriptorError
from pacman_ros.tasks.registry import get_family

MODES = ("lockstep", "realtime")
RUNTIME_PARAMETERS = ("action_timeout", "resend_after", "rate_hz", "watchdog_timeout", "joint_states_every")
MAX_CATCH_UP_S = 0.1  # realtime: late ticks within this are made up; a longer stall is skipped, not burst through
STATUS_PERIOD_S = 1.0
LOG_THROTTLE_S = 5.0
RESET_WAIT_S = 5.0


@dataclass
class ResetRequest:
    """A ~/reset call handed to the control loop, which answers it with the episode it started."""

    done: threading.Event = field(default_factory=threading.Event)
    episode: int = -1


class SimNode(Node):
    """The simulator of the graph; its main thread owns the environment, other threads only hand it work."""

    def __init__(self) -> None:
        super().__init__(SIM)
        family = declare(
            self,
            "family",
            "halfcheetah_vel",
            "Task family of the simulated environment (a registry name, e.g. halfcheetah_vel, metaworld_mt50).",
            read_only=True,
        )
        seed = declare(self, "seed", 0, "Seed of the environment's first reset.", read_only=True)
        self.mode = declare(
            self,
            "mode",
            "lockstep",
            "Clock: 'lockstep' (one step per answering action, for "
            "evaluation) or 'realtime' (fixed rate, zero-order hold, watchdog).",
            read_only=True,
        )
        self.action_timeout = declare(
            self,
            "action_timeout",
            0.5,
            "lockstep: seconds to wait for the action that "
            "answers the current step before sending the observation again.",
            float_range=(0.001, 3600.0),
        )
        self.resend_after = declare(
            self,
            "resend_after",
            0.005,
            "Seconds without an answer after which the observation is sent again (a lost packet), at least 3x "
            "the smoothed answer time: lockstep doubles the wait at each resend up to action_timeout; realtime "
            "resends once per tick, if that is shorter than the control period. 0: lockstep resends at "
            "action_timeout only, realtime never.",
            float_range=(0.0, 3600.0),
        )
        self.rate_hz = declare(
            self,
            "rate_hz",
            0.0,
            "realtime: control rate in steps per second; 0: the env's own, 1 / its control period (dt).",
            float_range=(0.0, 10_000.0),
        )
        self.allow_rate_mismatch = declare(
            self,
            "allow_rate_mismatch",
            False,
            "realtime: accept a rate_hz more than 1 % off 1 / the env's dt (simulated time then runs faster or "
            "slower than the wall clock, and the members act at another period than they were trained at).",
            read_only=True,
        )
        self.watchdog_timeout = declare(
            self,
            "watchdog_timeout",
            0.1,
            "realtime: seconds without a new action after which the safe action (zeros) is applied and reported.",
            float_range=(0.0001, 3600.0),
        )
        self.joint_states_every = declare(
            self,
            "joint_states_every",
            1,
            "Publish joint_states (sensor_msgs/JointState) every N env steps (0: never).",
            int_range=(0, 1_000_000),
        )
        if self.mode not in MODES:
            raise ConfigurationError(f"parameter 'mode' is {self.mode!r}: expected one of {', '.join(MODES)}")
        if self.mode == "realtime" and uses_sim_time(self):
            raise ConfigurationError(
                f"parameter '{USE_SIM_TIME}' is true in realtime mode: expected false (only the lockstep sim "
                "publishes /clock; in real time the stamps are wall time)"
            )
        try:
            self.family = get_family(family)
            self.env = make_env(self.family, seed=seed)
        except (DescriptorError, ValueError) as err:
            raise ConfigurationError(f"parameter 'family': {err}") from None
        self.rate_hz = self._rate(self.rate_hz)
        if self.mode == "realtime" and (problem := self._rate_problems(self.rate_hz, self.watchdog_timeout)):
            raise ConfigurationError(problem)
        self.add_on_set_parameters_callback(self.on_set_parameters)
        self.add_post_set_parameters_callback(self.on_parameters_set)
        self.episodes = SimEpisodes(self.env, _RosEpisodeSink(self))
        self.hold = ActionHold(self.episodes, self.report_watchdog)  # realtime
        # Counters of the clocks (main thread writes, status timer reads); the episodes and the hold keep theirs.
        self.timeouts = 0
        self.resends = 0
        self.answer_time = AnswerTime()  # how long answers take: a resend waits for a slow one
        self.skipped_ticks = 0
        self.ignored = 0
        self.rate_mark = (0, time.monotonic())
        # Work handed over by the executor thread.
        self.lock = threading.Lock()
        self.reset_requests: list[ResetRequest] = []

        self.hot = HotLoop(self)
        self.diagnostics = Diagnostics(self)
        self.obs_pub = create_graph_publisher(self, Observation, OBSERVATION_TOPIC)
        self.joint_pub = create_graph_publisher(self, JointState, JOINT_STATES_TOPIC)
        self.episode_pub = create_graph_publisher(self, EpisodeResult, EPISODE_TOPIC)
        self.task_pub = create_graph_publisher(self, CommitteeSelection, SIM_TASK_TOPIC)
        # Lock step: the sim is the clock (/clock), and its stamps are simulated time under use_sim_time.
        self.clock = SimClock(self, self.env.mujoco_env.dt) if self.mode == "lockstep" else None
        self.sim_stamps = self.clock is not None and uses_sim_time(self)
        self.obs_msg = Observation()
        self.joint_msg = JointState()
        self.selection_sub = self.hot.subscribe(CommitteeSelection, SELECTION_TOPIC)  # selections come first
        # Both clocks act on the newest action only: best effort, so a lost one does not stall those after it
        # (a reliable reader waits for the repair); the observation sent again brings a lost answer again.
        self.hot.subscribe(Action, ACTION_TOPIC, NEWEST)
        self.create_service(Trigger, "~/reset", self.on_reset)
        steady_timer(self, STATUS_PERIOD_S, self.report_status)
        self.get_logger().info(
            f"{self.mode} sim of {self.family.name}: obs {self.family.obs_dim}, "
            f"action {self.family.action_dim}, task {self.env.task.task_id}"
        )

    # -- parameters (executor thread) ----------------------------------------------------------
    def _rate(self, rate_hz: float) -> float:
        """A rate_hz as set, with 0 meaning the env's own rate."""
        return rate_hz or 1.0 / self.env.mujoco_env.dt

    def _rate_problems(self, rate: float, timeout: float) -> str:
        """Why a realtime rate and watchdog do not fit the env ("" where they do)."""
        if not self.allow_rate_mismatch and (problem := rate_problem(rate, self.env.mujoco_env.dt, "the env's dt")):
            return f"parameter 'rate_hz': {problem}"
        if timeout < 1.0 / rate:
            return (
                f"watchdog_timeout {timeout:g} s is shorter than one control period ({1.0 / rate:g} s at "
                f"{rate:g} Hz): expected watchdog_timeout >= 1 / rate_hz"
            )
        return ""

    def on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        """Validate only (ROS 2 may still refuse the change after this callback): state changes in on_parameters_set."""
        new = {p.name: p.value for p in parameters}
        if self.mode == "realtime" and ("rate_hz" in new or "watchdog_timeout" in new):
            rate = self._rate(new.get("rate_hz", self.rate_hz))
            if problem := self._rate_problems(rate, new.get("watchdog_timeout", self.watchdog_timeout)):
                return refuse(problem)
        return accept()

    def on_parameters_set(self, parameters: list[Parameter]) -> None:
        """Commit parameters that were accepted and set."""
        for parameter in parameters:
            if parameter.name in RUNTIME_PARAMETERS:
                value = self._rate(parameter.value) if parameter.name == "rate_hz" else parameter.value
                setattr(self, parameter.name, value)

    # -- hand-over from the executor thread ----------------------------------------------------
    def on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        reset = ResetRequest()
        with self.lock:
            self.reset_requests.append(reset)
        self.hot.wake()
        response.success = reset.done.wait(RESET_WAIT_S)
        response.message = (
            reset_answer(reset.episode)
            if response.success
            else f"the control loop did not reset within {RESET_WAIT_S:g} s"
        )
        return response

    # -- the control loop (main thread) --------------------------------------------------------
    def run(self) -> bool:
        self.hot.start()
        self.task_pub.publish(sim_task_message(self.env.task, None, 0))  # following no selection yet
        self.episodes.start_episode()
        if self.mode == "lockstep":
            self.run_lockstep()
        else:
            self.run_realtime()
        return self.hot.background_error is None

    def run_lockstep(self) -> None:
        episodes = self.episodes
        wait = ResendSchedule()

        def restart() -> None:  # a new observation went out (or a selection came): a new wait for its answer
            wait.restart(time.monotonic(), self.answer_time.resend_after(self.resend_after), self.action_timeout)

        restart()
        while self.hot.ok():
            taken, woken = self.hot.wait(wait.deadline - time.monotonic())
            if woken and self.apply_resets():
                restart()
            for sub, action in taken:
                if sub is self.selection_sub:  # selections come first: they were added first
                    self.take_selection(action)
                    restart()
                elif episodes.answers(action.episode, action.step, action.member):
                    if not wait.resent:
                        self.answer_time.observe(time.monotonic() - wait.started)
                    episodes.apply(from_wire(action.action), action.member)
                    restart()
                else:
                    self.ignored += 1
            due = wait.due(time.monotonic())
            if due is Due.RESEND and episodes.gate is not None:  # nobody answers before a selection anyway
                self.resends += 1
                episodes.resend()
            elif due is Due.TIMEOUT:
                self.timeouts += 1
                if episodes.gate is None:
                    self.get_logger().info(
                        "waiting for a selection on /pacman/selection", throttle_duration_sec=LOG_THROTTLE_S
                    )
                else:
                    self.get_logger().warning(
                        f"no action from member {episodes.gate} for episode {episodes.episode} step {episodes.step} "
                        f"within {self.action_timeout:g} s: sending the observation again",
                        throttle_duration_sec=LOG_THROTTLE_S,
                    )
                episodes.resend()
                restart()
                wait.resent = True  # the answer may be to the first send: not timed

    def run_realtime(self) -> None:
        next_tick = time.monotonic() + 1.0 / self.rate_hz
        resend_at = math.inf
        sent_at, resent = time.monotonic(), True  # when this tick's observation went out; whether it went out twice
        while self.hot.ok():
            period = 1.0 / self.rate_hz  # rate_hz may be set at run time
            taken, woken = self.hot.wait(min(next_tick, resend_at) - time.monotonic())
            if woken:
                self.apply_resets()
            for sub, action in taken:
                if sub is self.selection_sub:
                    self.take_selection(action)  # sends the observation again, for the member it selects
                    resent = True
                    continue
                answers_now = not self.hold.answered()
                if not self.hold.offer(
                    action.episode, action.step, action.member, from_wire(action.action), time.monotonic()
                ):
                    self.ignored += 1
                elif answers_now and self.hold.answered() and not resent:  # an answer later than a tick counts as one
                    self.answer_time.observe(min(time.monotonic() - sent_at, period))
            now = time.monotonic()
            if now >= next_tick:
                self.hold.tick(now, self.watchdog_timeout)
                after = self.answer_time.resend_after(self.resend_after)
                sent_at, resent = now, False
                resend_at = now + after if 0.0 < after < period else math.inf
                next_tick += period
                behind = now - next_tick
                if behind > MAX_CATCH_UP_S:  # a long stall: drop its ticks rather than burst through them
                    self.skipped_ticks += int(behind / period) + 1
                    next_tick = now + period
            elif now >= resend_at:  # once per tick: the next tick sends a new observation anyway
                resend_at = math.inf
                if self.episodes.gate is not None and not self.hold.answered():
                    self.resends += 1
                    resent = True
                    self.episodes.resend()

    def apply_resets(self) -> bool:
        """Between two steps: the ~/reset requests; True if a new episode started."""
        with self.lock:
            resets, self.reset_requests = self.reset_requests, []
        if not resets:
            return False
        self.episodes.restart("reset requested on ~/reset", fault=False)
        for reset in resets:
            reset.episode = self.episodes.episode
            reset.done.set()
        return True

    def take_selection(self, selection: CommitteeSelection) -> None:
        self.episodes.take_selection(
            selection.member, selection.task_id, from_wire(selection.parameters), selection.sequence
        )
        self.task_pub.publish(sim_task_message(self.env.task, self.episodes.gate, selection.sequence))

    def close(self) -> None:
        self.hot.close()
        self.env.close()

    # -- what the episodes report (main thread) --------------------------------------------------
    def stamp(self, stamp: Time) -> None:
        """Simulated time (lock step under use_sim_time), else the wall clock."""
        if self.clock is not None and self.sim_stamps:
            self.clock.stamp(stamp, self.episodes.steps)
        else:
            stamp_now(stamp)

    def publish_observation(
        self, obs: np.ndarray, reward: float, terminated: bool, truncated: bool, success: bool
    ) -> None:
        msg = self.obs_msg
        msg.episode, msg.step = self.episodes.episode, self.episodes.step
        msg.observation = to_wire(obs)
        msg.reward, msg.terminated, msg.truncated, msg.success = reward, terminated, truncated, success
        if self.clock is not None:  # the time of this state goes out before the state itself
            self.clock.publish(self.episodes.steps)
        self.stamp(msg.header.stamp)
        self.obs_pub.publish(msg)

    def publish_joint_states(self) -> None:
        """After each env step, every ``joint_states_every`` steps."""
        if not self.joint_states_every or self.episodes.steps % self.joint_states_every:
            return
        msg = self.joint_msg
        msg.name = self.env.joint_names()
        msg.position = to_wire(self.env.joint_positions())
        msg.velocity = to_wire(self.env.joint_velocities())
        self.stamp(msg.header.stamp)
        self.joint_pub.publish(msg)

    def publish_result(self, outcome: EpisodeOutcome) -> None:
        result = EpisodeResult(
            episode=outcome.episode,
            task_id=outcome.task_id,
            member=outcome.member,
            episode_return=outcome.episode_return,
            success=outcome.success,
            length=outcome.length,
        )
        self.stamp(result.header.stamp)
        self.episode_pub.publish(result)

    def report_watchdog(self, change: WatchdogChange) -> None:
        """Before the tick's step: the episode and step it names are the ones the watchdog judged."""
        if change.tripped:
            self.get_logger().warning(change.message)
            values = {
                "episode": self.episodes.episode,
                "step": self.episodes.step,
                "selected_member": self.episodes.gate,
            }
            self.diagnostics.publish(WARN, change.message, values, part="watchdog")
        else:
            self.get_logger().info(change.message)
            self.diagnostics.publish(OK, change.message, {"safe_action_steps": self.hold.safe_steps}, part="watchdog")

    def report_fault(self, reason: str) -> None:
        self.get_logger().error(reason)
        self.diagnostics.publish(
            WARN, reason, {"episode": self.episodes.episode, "step": self.episodes.step}, part="fault"
        )

    # -- status (executor thread) --------------------------------------------------------------
    def report_status(self) -> None:
        episodes = self.episodes
        steps, then = self.rate_mark
        now = time.monotonic()
        rate = (episodes.steps - steps) / max(now - then, 1e-9)
        self.rate_mark = (episodes.steps, now)
        values: dict[str, object] = {
            ROLE_KEY: WORLD,
            "mode": self.mode,
            "family": self.family.name,
            "task_id": self.env.task.task_id,
            "selected_member": episodes.gate,
            "episode": episodes.episode,
            "step": episodes.step,
            "steps": episodes.steps,
            "steps_per_s": round(rate, 1),
            "timeouts": self.timeouts,
            "resends": self.resends,
            "safe_action_steps": self.hold.safe_steps,
            "skipped_ticks": self.skipped_ticks,
            "fresh_action_ticks": self.hold.fresh_ticks,
            "watchdog_active": self.hold.watchdog_active,
            "ignored_actions": self.ignored,
            "refused_actions": episodes.refused,
            "faults": episodes.faults,
            "last_fault": episodes.last_fault,
            "episodes": episodes.episodes_done,
        }
        result = episodes.last_result
        if result is not None:
            values.update(
                last_task_id=result.task_id,
                last_member=result.member,
                last_return=round(result.episode_return, 4),
                last_length=result.length,
                last_success=result.success,
            )
        level = WARN if self.hold.watchdog_active else OK
        summary = f"{self.mode}, {rate:.0f} steps/s, episode {episodes.episode}, task {self.env.task.task_id}"
        if self.hold.watchdog_active:
            summary += ", watchdog: applying the safe action"
        self.diagnostics.publish(level, summary, values)


class _RosEpisodeSink:
    """The sim node as the episodes' EpisodeSink: every event becomes a message or a log line."""

    def __init__(self, node: SimNode) -> None:
        self.node = node
        self.observation = node.publish_observation
        self.stepped = node.publish_joint_states
        self.result = node.publish_result
        self.fault = node.report_fault

    def info(self, message: str) -> None:
        self.node.get_logger().info(message)

    def refusal(self, message: str) -> None:
        self.node.get_logger().error(message, throttle_duration_sec=LOG_THROTTLE_S)


def main(argv: list[str] | None = None) -> int:
    return run_node(
        SimNode,
        argv,
        "pacman-sim",
        "Simulation node: one MuJoCo environment stepped by /pacman/action, publishing /sim/observation.",
    )


if __name__ == "__main__":
    raise SystemExit(main())
