"""pacman-sim: one MuJoCo environment of a task family, driven over ROS.

Publishes /sim/observation, /sim/joint_states and /pacman/episode; takes actions from
/pacman/action and the task from /pacman/selection; offers ~/reset. Two clocks (parameter ``mode``):

- ``lockstep``: one env step per Action that answers the current (episode, step). If none comes within
  ``action_timeout``, the observation is sent again (a policy that started late gets it).
- ``realtime``: a step every 1/``rate_hz`` seconds with the last action held (zero-order hold, also
  across a member switch until the new member's first action); when no action has come for
  ``watchdog_timeout`` the safe action (zeros, clipped to the action space) is applied and reported
  (log and /diagnostics) until actions come back. Simulated time follows the wall clock: a tick that
  comes late (the process was not scheduled in time, common on a loaded machine) is made up at once,
  up to ``MAX_CATCH_UP_S`` behind; a longer stall drops its ticks and counts them (``skipped_ticks``).

Why the task comes from /pacman/selection and not /pacman/task: the selection carries the task the
selector resolved (its id and parameters) together with the member that serves it, so the sim
switches the task and the member it takes actions from at the same control step. Actions from any
other member, or from any member before the first selection, are ignored.

Actions are clipped to the action space. A NaN or inf in an action or in the state, a simulator error
or a fault the environment reports (``info["fault"]``: MuJoCo caught an unstable state) ends the
episode with the reason logged and on /diagnostics, never the process.
"""

from __future__ import annotations

import math
import threading
import time

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from pacman_msgs.msg import Action, CommitteeSelection, EpisodeResult, Observation
from pacman_ros.nodes.diagnostics import OK, WARN, Diagnostics
from pacman_ros.nodes.hot_path import HotLoop
from pacman_ros.nodes.parameters import accept, declare, refuse
from pacman_ros.nodes.qos import (ACTION_TOPIC, EPISODE_TOPIC, JOINT_STATES_TOPIC, OBSERVATION_TOPIC,
                                  SELECTION_TOPIC, TOPIC_QOS)
from pacman_ros.nodes.runner import ConfigurationError, run_node
from pacman_ros.nodes.wire import from_wire, stamp_now, to_wire
from pacman_ros.tasks.family import DescriptorError
from pacman_ros.tasks.registry import get_family
from sim_bridge.env import make_env

MODES = ("lockstep", "realtime")
MAX_CATCH_UP_S = 0.1  # realtime: late ticks within this are made up; a longer stall is skipped, not burst through
STATUS_PERIOD_S = 1.0
LOG_THROTTLE_S = 5.0
RESET_WAIT_S = 5.0


class SimNode(Node):
    """The simulator of the graph; its main thread owns the environment, other threads only hand it work."""

    def __init__(self) -> None:
        super().__init__("pacman_sim")
        family = declare(self, "family", "halfcheetah_vel", "Task family of the simulated environment "
                         "(a registry name, e.g. halfcheetah_vel, metaworld_mt50).", read_only=True)
        seed = declare(self, "seed", 0, "Seed of the environment's first reset.", read_only=True)
        self.mode = declare(self, "mode", "lockstep", "Clock: 'lockstep' (one step per answering action, for "
                            "evaluation) or 'realtime' (fixed rate, zero-order hold, watchdog).", read_only=True)
        self.action_timeout = declare(self, "action_timeout", 0.5, "lockstep: seconds to wait for the action that "
                                      "answers the current step before sending the observation again.",
                                      float_range=(0.001, 3600.0))
        self.rate_hz = declare(self, "rate_hz", 50.0, "realtime: control rate in steps per second.",
                               float_range=(0.1, 10_000.0))
        self.watchdog_timeout = declare(self, "watchdog_timeout", 0.1, "realtime: seconds without a new action "
                                        "after which the safe action (zeros) is applied and reported.",
                                        float_range=(0.0001, 3600.0))
        self.joint_states_every = declare(self, "joint_states_every", 1, "Publish /sim/joint_states every N env "
                                          "steps (0: never).", int_range=(0, 1_000_000))
        if self.mode not in MODES:
            raise ConfigurationError(f"parameter 'mode' is {self.mode!r}: expected one of {', '.join(MODES)}")
        if self.mode == "realtime" and self.watchdog_timeout < 1.0 / self.rate_hz:
            raise ConfigurationError(self._watchdog_problem(self.watchdog_timeout, self.rate_hz))
        try:
            self.family = get_family(family)
            self.env = make_env(self.family, seed=seed)
        except (DescriptorError, ValueError) as err:
            raise ConfigurationError(f"parameter 'family': {err}") from None
        self.add_on_set_parameters_callback(self.on_set_parameters)
        space = self.env.action_space
        self.action_low = np.asarray(space.low, dtype=np.float64)
        self.action_high = np.asarray(space.high, dtype=np.float64)
        self.safe_action = np.clip(np.zeros_like(self.action_low), self.action_low, self.action_high)

        # Episode state: main thread only.
        self.episode = -1
        self.step = 0
        self.obs = np.zeros(0)
        self.episode_return = 0.0
        self.episode_success = False
        self.last_member = -1
        self.episode_task_id = ""  # what the episode reports; a switch needing a reset ends it under the old task
        self.gate: int | None = None  # the selected member; None until the first selection
        self.held: Action | None = None  # realtime: the action being held
        self.held_at = 0.0
        self.watchdog_active = False
        # Counters (main thread writes, status timer reads).
        self.steps = 0
        self.timeouts = 0
        self.safe_steps = 0
        self.skipped_ticks = 0
        self.ignored = 0
        self.refused = 0
        self.faults = 0
        self.last_fault = ""
        self.episodes_done = 0
        self.last_result: EpisodeResult | None = None
        self.rate_mark = (0, time.monotonic())
        # Work handed over by the executor thread.
        self.lock = threading.Lock()
        self.reset_requests: list[threading.Event] = []

        self.hot = HotLoop(self)
        self.diagnostics = Diagnostics(self)
        self.obs_pub = self.create_publisher(Observation, OBSERVATION_TOPIC, TOPIC_QOS[OBSERVATION_TOPIC])
        self.joint_pub = self.create_publisher(JointState, JOINT_STATES_TOPIC, TOPIC_QOS[JOINT_STATES_TOPIC])
        self.episode_pub = self.create_publisher(EpisodeResult, EPISODE_TOPIC, TOPIC_QOS[EPISODE_TOPIC])
        self.obs_msg = Observation()
        self.joint_msg = JointState()
        self.selection_sub = self.hot.add(self.create_subscription(
            CommitteeSelection, SELECTION_TOPIC, lambda _: None, TOPIC_QOS[SELECTION_TOPIC], callback_group=self.hot.group))
        self.hot.add(self.create_subscription(Action, ACTION_TOPIC, lambda _: None, TOPIC_QOS[ACTION_TOPIC],
                                              callback_group=self.hot.group))
        self.create_service(Trigger, "~/reset", self.on_reset)
        self.create_timer(STATUS_PERIOD_S, self.report_status)
        self.get_logger().info(f"{self.mode} sim of {self.family.name}: obs {self.env.observation_space.shape[0]}, "
                               f"action {self.action_low.shape[0]}, task {self.env.task.task_id}")

    # -- parameters (executor thread) ----------------------------------------------------------
    @staticmethod
    def _watchdog_problem(timeout: float, rate: float) -> str:
        return (f"watchdog_timeout {timeout:g} s is shorter than one control period ({1.0 / rate:g} s at "
                f"{rate:g} Hz): expected watchdog_timeout >= 1 / rate_hz")

    def on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        new = {p.name: p.value for p in parameters}
        rate = new.get("rate_hz", self.rate_hz)
        timeout = new.get("watchdog_timeout", self.watchdog_timeout)
        if self.mode == "realtime" and ("rate_hz" in new or "watchdog_timeout" in new) and timeout < 1.0 / rate:
            return refuse(self._watchdog_problem(timeout, rate))
        for name in ("action_timeout", "rate_hz", "watchdog_timeout", "joint_states_every"):
            if name in new:
                setattr(self, name, new[name])
        return accept()

    # -- hand-over from the executor thread ----------------------------------------------------
    def on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        done = threading.Event()
        with self.lock:
            self.reset_requests.append(done)
        self.hot.wake()
        response.success = done.wait(RESET_WAIT_S)
        response.message = (f"episode {self.episode} started" if response.success
                            else f"the control loop did not reset within {RESET_WAIT_S:g} s")
        return response

    # -- the control loop (main thread) --------------------------------------------------------
    def run(self) -> bool:
        self.hot.start()
        self.start_episode()
        if self.mode == "lockstep":
            self.run_lockstep()
        else:
            self.run_realtime()
        return self.hot.background_error is None

    def run_lockstep(self) -> None:
        deadline = time.monotonic() + self.action_timeout
        while self.hot.ok():
            taken, woken = self.hot.wait(deadline - time.monotonic())
            if woken and self.apply_resets():
                deadline = time.monotonic() + self.action_timeout
            for sub, action in taken:
                if sub is self.selection_sub:  # selections come first: they were added first
                    self.take_selection(action)
                    deadline = time.monotonic() + self.action_timeout
                elif action.episode == self.episode and action.step == self.step and self.member_ok(action.member):
                    self.apply(from_wire(action.action), action.member)
                    deadline = time.monotonic() + self.action_timeout
                else:
                    self.ignored += 1
            if time.monotonic() >= deadline:
                self.timeouts += 1
                if self.gate is None:
                    self.get_logger().info("waiting for a selection on /pacman/selection",
                                           throttle_duration_sec=LOG_THROTTLE_S)
                else:
                    self.get_logger().warning(
                        f"no action from member {self.gate} for episode {self.episode} step {self.step} within "
                        f"{self.action_timeout:g} s: sending the observation again", throttle_duration_sec=LOG_THROTTLE_S)
                self.publish_observation(0.0, False, False, False)
                deadline = time.monotonic() + self.action_timeout

    def run_realtime(self) -> None:
        next_tick = time.monotonic() + 1.0 / self.rate_hz
        while self.hot.ok():
            period = 1.0 / self.rate_hz  # rate_hz may be set at run time
            taken, woken = self.hot.wait(next_tick - time.monotonic())
            if woken:
                self.apply_resets()
            for sub, action in taken:
                if sub is self.selection_sub:
                    self.take_selection(action)
                    continue
                newer = self.held is None or (action.episode, action.step) >= (self.held.episode, self.held.step)
                if newer and action.episode <= self.episode and self.member_ok(action.member):
                    self.held, self.held_at = action, time.monotonic()
                else:
                    self.ignored += 1
            now = time.monotonic()
            if now >= next_tick:
                self.tick(now)
                next_tick += period
                behind = now - next_tick
                if behind > MAX_CATCH_UP_S:  # a long stall: drop its ticks rather than burst through them
                    self.skipped_ticks += int(behind / period) + 1
                    next_tick = now + period

    def tick(self, now: float) -> None:
        """One real-time step: the held action if fresh, else the safe action and a watchdog report."""
        age = now - self.held_at
        if self.held is not None and age <= self.watchdog_timeout:
            if self.watchdog_active:
                self.watchdog_active = False
                self.get_logger().info(f"watchdog: actions from member {self.held.member} are back")
                self.diagnostics.publish(OK, f"watchdog: actions from member {self.held.member} are back",
                                         {"safe_action_steps": self.safe_steps}, part="watchdog")
            self.apply(from_wire(self.held.action), self.held.member)
            return
        self.safe_steps += 1
        if not self.watchdog_active:
            self.watchdog_active = True
            waited = f"for {age:.3f} s" if self.held_at else "yet"
            message = (f"watchdog: no valid action from member {self.gate} {waited} (timeout {self.watchdog_timeout:g} s): "
                       "applying the safe action (zeros)")
            self.get_logger().warning(message)
            self.diagnostics.publish(WARN, message, {"episode": self.episode, "step": self.step,
                                                     "selected_member": self.gate}, part="watchdog")
        self.apply(self.safe_action, -1)

    def member_ok(self, member: int) -> bool:
        """Only the selected member acts; before the first selection nobody does (the task is not known yet)."""
        return member == self.gate

    def apply_resets(self) -> bool:
        """Between two steps: the ~/reset requests; True if a new episode started."""
        with self.lock:
            resets, self.reset_requests = self.reset_requests, []
        if not resets:
            return False
        self.end_episode("reset requested on ~/reset", fault=False)
        self.start_episode()
        for done in resets:
            done.set()
        return True

    def take_selection(self, selection: CommitteeSelection) -> None:
        """Switch task and acting member together; the new member answers the current step."""
        previous = self.gate
        self.gate = selection.member
        params = from_wire(selection.parameters)
        try:
            task = self.family.resolve(task_id=selection.task_id, params=params if params.size else None)
        except DescriptorError as err:
            self.fault(f"selection {selection.sequence} names no task of {self.family.name}: {err}; "
                       f"keeping task {self.env.task.task_id}")
            task = self.env.task
        self.get_logger().info(f"selection {selection.sequence}: member {previous} -> {self.gate}, task "
                               f"{task.task_id}, at episode {self.episode} step {self.step}")
        if task.task_id != self.env.task.task_id or not np.array_equal(task.params, self.env.task.params):
            if self.env.set_task(task):
                self.end_episode(f"task changed to {task.task_id}", fault=False)
                self.start_episode()
                return
            self.episode_task_id = task.task_id  # a live switch: the episode goes on under the new task
        self.publish_observation(0.0, False, False, False)

    def apply(self, action: np.ndarray, member: int) -> None:
        """One env step with a member's action (clipped), or the end of the episode on a fault."""
        if action.shape != self.action_low.shape:
            self.refused += 1
            self.get_logger().error(f"refused an action of size {action.size} from member {member}: expected "
                                    f"{self.action_low.size}", throttle_duration_sec=LOG_THROTTLE_S)
            return
        if not np.all(np.isfinite(action)):
            self.held = None  # realtime: never hold an invalid command; the watchdog applies the safe action
            self.fault(f"non-finite action from member {member} at episode {self.episode} step {self.step}")
            self.end_episode("non-finite action")
            self.start_episode()
            return
        try:
            obs, reward, terminated, truncated, info = self.env.step(np.clip(action, self.action_low, self.action_high))
        except Exception as err:  # a simulator error ends the episode, not the process
            self.fault(f"env step failed at episode {self.episode} step {self.step}: {type(err).__name__}: {err}")
            self.end_episode("simulator error")
            self.start_episode()
            return
        self.last_member = member
        reward = float(reward)
        if not (np.all(np.isfinite(obs)) and math.isfinite(reward)):
            self.fault(f"non-finite state or reward at episode {self.episode} step {self.step + 1}")
            self.end_episode("non-finite state")
            self.start_episode()
            return
        self.step += 1
        self.steps += 1
        self.obs = obs
        self.episode_return += reward
        if "fault" in info:  # the simulator caught a bad state (and truncated the episode): say why it ended
            self.fault(f"simulator fault at episode {self.episode} step {self.step}: {info['fault']}")
        success = bool(info.get("success", False))
        self.episode_success = self.episode_success or success
        self.publish_observation(reward, bool(terminated), bool(truncated), success)
        if self.joint_states_every and self.steps % self.joint_states_every == 0:
            self.publish_joint_states()
        if terminated or truncated:
            self.publish_result()
            self.start_episode()

    def fault(self, reason: str) -> None:
        self.faults += 1
        self.last_fault = reason
        self.get_logger().error(reason)
        self.diagnostics.publish(WARN, reason, {"episode": self.episode, "step": self.step}, part="fault")

    def start_episode(self) -> None:
        obs, _ = self.env.reset()
        self.episode += 1
        self.step = 0
        self.obs = obs
        self.episode_return = 0.0
        self.episode_success = False
        self.last_member = -1
        self.episode_task_id = self.env.task.task_id
        self.publish_observation(0.0, False, False, False)

    def end_episode(self, reason: str, fault: bool = True) -> None:
        """End the running episode early: its last state goes out marked truncated, then its result."""
        if self.step == 0 and not fault:
            return  # nothing was played: no result to report
        self.get_logger().info(f"episode {self.episode} ended at step {self.step}: {reason}")
        self.publish_observation(0.0, False, True, False)
        self.publish_result()

    def publish_observation(self, reward: float, terminated: bool, truncated: bool, success: bool) -> None:
        msg = self.obs_msg
        msg.episode, msg.step = self.episode, self.step
        msg.observation = to_wire(self.obs)
        msg.reward, msg.terminated, msg.truncated, msg.success = reward, terminated, truncated, success
        stamp_now(msg.header.stamp)
        self.obs_pub.publish(msg)

    def publish_joint_states(self) -> None:
        msg = self.joint_msg
        msg.name = self.env.joint_names()
        msg.position = to_wire(self.env.joint_positions())
        msg.velocity = to_wire(self.env.joint_velocities())
        stamp_now(msg.header.stamp)
        self.joint_pub.publish(msg)

    def publish_result(self) -> None:
        result = EpisodeResult(task_id=self.episode_task_id, member=self.last_member,
                               episode_return=self.episode_return, success=self.episode_success, length=self.step)
        self.episode_pub.publish(result)
        self.episodes_done += 1
        self.last_result = result

    def close(self) -> None:
        self.hot.close()
        self.env.close()

    # -- status (executor thread) --------------------------------------------------------------
    def report_status(self) -> None:
        steps, then = self.rate_mark
        now = time.monotonic()
        rate = (self.steps - steps) / max(now - then, 1e-9)
        self.rate_mark = (self.steps, now)
        values: dict[str, object] = {
            "mode": self.mode, "family": self.family.name, "task_id": self.env.task.task_id,
            "episode": self.episode, "step": self.step, "selected_member": self.gate,
            "steps": self.steps, "steps_per_s": round(rate, 1), "timeouts": self.timeouts,
            "safe_action_steps": self.safe_steps, "skipped_ticks": self.skipped_ticks,
            "watchdog_active": self.watchdog_active, "ignored_actions": self.ignored, "refused_actions": self.refused,
            "faults": self.faults, "last_fault": self.last_fault, "episodes": self.episodes_done}
        result = self.last_result
        if result is not None:
            values.update(last_task_id=result.task_id, last_member=result.member,
                          last_return=round(result.episode_return, 4), last_length=result.length,
                          last_success=result.success)
        level = WARN if self.watchdog_active else OK
        summary = f"{self.mode}, {rate:.0f} steps/s, episode {self.episode}, task {self.env.task.task_id}"
        if self.watchdog_active:
            summary += ", watchdog: applying the safe action"
        self.diagnostics.publish(level, summary, values)


def main(argv: list[str] | None = None) -> int:
    return run_node(SimNode, argv, "pacman-sim",
                    "Simulation node: one MuJoCo environment stepped by /pacman/action, publishing /sim/observation.")


if __name__ == "__main__":
    raise SystemExit(main())
