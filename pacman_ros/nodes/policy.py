"""pacman-policy: one committee member, acting only while the selector has selected it.

The member answers every observation on /sim/observation with an Action for the same (episode,
step), conditioned on the selection's task parameters. A member standing by leaves observations
queued in DDS (its process does no work per control step); on becoming selected it answers the
latest one at once, so the first action after a switch is at most one control step late. With
``observe_standing_by: false`` a process none of whose members acts drops its observation
subscription, so that DDS delivers it nothing; on a switch to it the new reader must match first,
which costs the first action 12-20 ms more here (docs/graph.md has both figures).

A managed (lifecycle) node: ``configure`` validates and loads the checkpoint (a failure is logged and
put on /diagnostics with the reason, and the node stays unconfigured), ``activate`` starts answering
observations, ``deactivate`` stops, ``cleanup`` drops the weights. pacman-launch drives every policy
to active (``autostart: false``); a node started by hand configures and activates itself and exits
with code 2 when its checkpoint cannot be used, as an unmanaged node did.

Setting the ``checkpoint`` parameter swaps the member's weights at run time: the new file is loaded
and validated (family, dimensions, path inside ``allowed_checkpoint_dirs``) in the parameter
service's thread, off the control path; a bad file is refused through SetParametersResult with the
reason and the old weights keep acting; a good one is swapped in between two control steps.

A recurrent ONNX member (state inputs and outputs, RSL-RL's LSTM export) carries its state from one observation
to the next; it starts from zeros at an episode's start (the observation's episode number changes or its step is
0), when this member becomes selected after another, when the node becomes active and after a checkpoint swap,
and an observation sent again is answered from the state it was first answered from (nodes/recurrent_state.py).
Each node holds its own member: hidden state never crosses members.

The read-only ``backend`` parameter picks the runtime: ``numpy`` (Policy.act on the safetensors
checkpoint) or ``onnx`` (onnxruntime on the member's ONNX export; then ``checkpoint`` names an .onnx
file, and the manifest's one is checked against both sha256s it lists). ``auto``, the default, takes
numpy where the manifest lists a checkpoint and onnx for an imported member that has only an ONNX file.
"""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus
from rcl_interfaces.msg import SetParametersResult
from rclpy.lifecycle import LifecycleState, TransitionCallbackReturn
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.subscription import Subscription

from pacman_msgs.msg import Action, CommitteeSelection, Observation
from pacman_ros.committee.directory import checkpoint_path, onnx_path
from pacman_ros.committee.manifest import ManifestError
from pacman_ros.nodes import cdr
from pacman_ros.nodes.committee_loader import declare_committee
from pacman_ros.nodes.diagnostics import ERROR, OK, Diagnostics
from pacman_ros.nodes.graph_parts import MEMBER, ROLE_KEY
from pacman_ros.nodes.hot_path import HotLoop
from pacman_ros.nodes.lifecycle_guard import ACTIVE, INACTIVE, UNCONFIGURED, ManagedNode
from pacman_ros.nodes.names import POLICY, policy_node
from pacman_ros.nodes.parameters import accept, declare, refuse
from pacman_ros.nodes.policy_status import policy_status_values
from pacman_ros.nodes.qos import ACTION_TOPIC, NEWEST, OBSERVATION_TOPIC, SELECTION_TOPIC, create_graph_publisher
from pacman_ros.nodes.recurrent_state import StateKeeper
from pacman_ros.nodes.runner import ConfigurationError, run_node
from pacman_ros.nodes.sim_time import Stamper, steady_timer
from pacman_ros.nodes.wire import from_wire
from pacman_ros.policy.checkpoint import CheckpointError
from pacman_ros.policy.inference import Policy, load_member
from pacman_ros.robot.layout import SampleError

if TYPE_CHECKING:
    from pacman_ros.policy.onnx_member import OnnxPolicy

BACKENDS = ("auto", "numpy", "onnx")
STATUS_PERIOD_S = 1.0
IDLE_WAIT_S = 0.5


def inside(path: Path, directories: list[Path]) -> bool:
    """True if ``path`` (already resolved) lies in one of ``directories`` (resolved)."""
    return any(path.is_relative_to(d) for d in directories)


class PolicyNode(ManagedNode):
    """Subscribes /pacman/selection and /sim/observation, publishes /pacman/action and /diagnostics."""

    def __init__(self, member: int | None = None, hot: HotLoop | None = None) -> None:
        """``member``: this node serves that member, as ``pacman_policy_<member>`` (several nodes in one process,
        nodes/policy_host.py); None: as the ``member`` parameter says, named as the command line remaps it.
        ``hot``: the process's control path, shared with the other members there; None: a path of its own. A
        node of a host (``member`` given) has no status timer: the host's one timer calls every member's
        ``status``."""
        if member is None:
            super().__init__(POLICY)
        else:
            super().__init__(policy_node(member), [Parameter("member", value=member)])
        directory, self.manifest, self.family = declare_committee(self)
        self.member = declare(
            self,
            "member",
            0,
            "Index of the committee member this node serves (0..K-1).",
            read_only=True,
            int_range=(0, 1_000_000),
        )
        self.committee_dir = Path(directory).resolve()
        if self.member >= self.manifest.k:
            raise ConfigurationError(
                f"parameter 'member' is {self.member}, but the committee has {self.manifest.k} "
                f"members: expected 0..{self.manifest.k - 1}"
            )
        allowed = declare(
            self,
            "allowed_checkpoint_dirs",
            [str(self.committee_dir)],
            "Directories a checkpoint may be loaded from (a checkpoint outside them is refused).",
            read_only=True,
        )
        self.allowed_dirs = [Path(d).resolve() for d in allowed if d]
        if not self.allowed_dirs:
            raise ConfigurationError("parameter 'allowed_checkpoint_dirs' is empty: expected at least one directory")
        declare(
            self,
            "checkpoint",
            "",
            "Checkpoint file of this member (relative paths are relative to the committee directory); "
            "empty: the one the committee manifest names. Loaded at configure; setting it at run time swaps "
            "the weights.",
        )
        self.backend = declare(
            self,
            "backend",
            "auto",
            "Runtime of the member: numpy (Policy.act on the safetensors checkpoint), onnx (onnxruntime on "
            "the member's ONNX export; 'checkpoint' then names an .onnx file), or auto: numpy where the manifest "
            "lists a checkpoint for the member, onnx where it lists only an ONNX file (an imported member).",
            read_only=True,
        )
        if self.backend not in BACKENDS:
            raise ConfigurationError(f"parameter 'backend' is {self.backend!r}: expected one of {', '.join(BACKENDS)}")
        if self.backend == "auto":
            listed = self.manifest.members[self.member]
            self.backend = "onnx" if listed.checkpoint is None and listed.onnx is not None else "numpy"
        self.observe_standing_by = declare(
            self,
            "observe_standing_by",
            True,
            "Keep the observation subscription while this member stands by: selected, it answers the newest "
            "observation at once. false: the process drops it while none of its members acts, so DDS delivers it "
            "no observation (0.3-0.4 % of a core less at 50 Hz here), and the first action after a switch to it "
            "waits for the new reader to match (12-20 ms more here).",
            read_only=True,
        )
        autostart = self.declare_autostart()
        self.policy: Policy | OnnxPolicy | None = None  # loaded at configure, dropped at cleanup
        self.checkpoint = ""
        self.validated: tuple[Policy | OnnxPolicy, str] | None = None  # accepted by on_set_parameters, not yet set
        self.pending: tuple[Policy | OnnxPolicy, str] | None = None  # set: the control loop swaps it in
        self.swap_lock = threading.Lock()
        self.swaps = 0
        self.state_keeper = StateKeeper()  # when a recurrent member's state starts over (the control loop's)
        self.add_on_set_parameters_callback(self.on_set_parameters)
        self.add_post_set_parameters_callback(self.on_parameters_set)

        self.sequence = 0
        self.selected = False
        self.params = np.zeros(self.family.param_dim)
        self.latest: Any = None  # the newest Observation (as nodes/cdr.py reads it)
        self.actions = 0
        self.errors = 0
        self.errors_reported = 0
        self.last_error = ""
        self.rate_mark = (0, time.monotonic_ns())
        self.rate = 0.0

        self.diagnostics = Diagnostics(self)
        self.stamper = Stamper(self)  # simulated time under use_sim_time (the lock-step sim's /clock)
        self.publisher = create_graph_publisher(self, Action, ACTION_TOPIC)
        if hot is None:
            self.hot = HotLoop(self)
        else:
            self.hot = hot
            hot.add_node(self)
        if member is None:  # in a host, its one timer reports every member's: each timer wakes the shared executor
            steady_timer(self, STATUS_PERIOD_S, self.report_status)
        self.start(autostart, who=f"member {self.member}: ")

    # -- lifecycle transitions (executor thread) -------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Validate and load the checkpoint; on failure say why and stay unconfigured."""
        checkpoint = str(self.get_parameter("checkpoint").value)
        member = self.manifest.members[self.member]
        try:
            default = onnx_path if self.backend == "onnx" else checkpoint_path
            loaded = self.load(checkpoint or str(default(self.committee_dir, member)))
        except (ManifestError, CheckpointError) as err:
            return self.configure_failed(f"parameter 'checkpoint': {err}")
        with self.swap_lock:
            self.policy, self.checkpoint = loaded
        self.configured()
        self.get_logger().info(
            f"configured: member {self.member} ({self.manifest.members[self.member].name}): "
            f"{self.checkpoint} sha256 {loaded[0].sha256[:12]}"
        )
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Answer observations from the next control step (while selected)."""
        self.state = ACTIVE
        self.state_keeper.start_over()  # it saw none of the steps while inactive
        self.hot.wake()
        self.get_logger().info(f"active{' and selected' if self.selected else ''}")
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Stop answering; the weights stay loaded."""
        self.state = INACTIVE
        self.hot.wake()
        self.get_logger().info("inactive" + (": selected, the sim's watchdog covers" if self.selected else ""))
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Drop the weights (and any checkpoint waiting to be swapped in)."""
        with self.swap_lock:
            self.policy, self.checkpoint, self.validated, self.pending = None, "", None, None
        self.state = UNCONFIGURED
        self.get_logger().info("cleaned up: weights dropped")
        return TransitionCallbackReturn.SUCCESS

    # -- checkpoints (parameter service thread) ------------------------------------------------
    def load(self, value: str) -> tuple[Policy | OnnxPolicy, str]:
        """The validated policy and its resolved path; CheckpointError says why it cannot be used."""
        if not value:
            raise CheckpointError("expected a checkpoint path; got an empty string")
        path = Path(value) if os.path.isabs(value) else self.committee_dir / value
        resolved = path.resolve()
        if not inside(resolved, self.allowed_dirs):
            allowed = ", ".join(str(d) for d in self.allowed_dirs)
            raise CheckpointError(f"{resolved} is outside the allowed checkpoint directories ({allowed})")
        if self.backend == "onnx":
            return self.load_onnx(resolved), str(resolved)
        return load_member(resolved, self.family), str(resolved)

    def load_onnx(self, resolved: Path) -> OnnxPolicy:
        """An ONNX member; the manifest's own file must match both sha256s the manifest lists for it."""
        # Imported here: onnx and its dtype tables take half a second of CPU, which a numpy member never needs.
        from pacman_ros.policy.onnx_member import load_listed_onnx, load_onnx_member

        member = self.manifest.members[self.member]
        if member.onnx is not None and onnx_path(self.committee_dir, member).resolve() == resolved:
            return load_listed_onnx(self.committee_dir, member, self.family)
        return load_onnx_member(resolved, self.family)

    def on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        """Validate: load and check a new checkpoint here, off the control path. Nothing acts on it until
        on_parameters_set (ROS 2 may still refuse the change after this callback)."""
        for parameter in parameters:
            if parameter.name != "checkpoint":
                continue
            try:
                loaded = self.load(str(parameter.value))
            except CheckpointError as err:
                acting = f"{self.policy.sha256[:12]} keeps acting" if self.policy else "nothing loaded"
                self.get_logger().error(f"checkpoint refused, {acting}: {err}")
                return refuse(str(err))
            with self.swap_lock:
                self.validated = loaded
        return accept()

    def on_parameters_set(self, parameters: list[Parameter]) -> None:
        """Commit: hand the validated checkpoint to the control loop, which swaps it in between two steps."""
        if not any(parameter.name == "checkpoint" for parameter in parameters):
            return
        with self.swap_lock:
            taken, self.validated = self.validated, None
            if taken is not None and self.policy is not None:  # unconfigured: configure reads the parameter
                self.pending = taken
        if taken is None or self.policy is None:
            return
        self.hot.wake()
        self.get_logger().info(
            f"checkpoint {taken[1]} (sha256 {taken[0].sha256[:12]}) validated; "
            "swapping it in before the next control step"
        )

    # -- the control loop (main thread) --------------------------------------------------------
    def swap_pending(self) -> None:
        """Between two control steps: put a validated checkpoint in place."""
        with self.swap_lock:
            pending, self.pending = self.pending, None
            if pending is None or self.policy is None:
                return
            old = self.policy.sha256
            self.policy, self.checkpoint = pending
        self.state_keeper.start_over()  # new weights: a state of the old ones means nothing to them
        self.swaps += 1
        where = f" at episode {self.latest.episode} step {self.latest.step}" if self.latest else ""
        self.get_logger().info(f"checkpoint swapped{where}: {old[:12]} -> {self.policy.sha256[:12]}")

    def take_selection(self, selection: CommitteeSelection) -> None:
        params = np.array(selection.parameters, dtype=np.float64)
        if params.shape != (self.family.param_dim,) or not np.all(np.isfinite(params)):
            self.get_logger().error(
                f"ignored selection {selection.sequence}: expected {self.family.param_dim} finite "
                f"task parameter(s); got {list(selection.parameters)}"
            )
            return
        was_selected = self.selected
        self.selected, self.params, self.sequence = selection.member == self.member, params, selection.sequence
        if self.selected and not was_selected:
            self.state_keeper.start_over()  # another member acted until now
            self.get_logger().info(f"selected (sequence {selection.sequence}), task parameters {params[:4].tolist()}")
        elif was_selected and not self.selected:
            self.get_logger().info(
                f"deselected (sequence {selection.sequence}): member {selection.member} serves the task"
            )

    def answer(self, observation: Any) -> None:
        """Publish the action for one observation (not for an episode's last state: nothing follows it)."""
        policy = self.policy
        if observation.terminated or observation.truncated or policy is None:
            return
        try:
            self.state_keeper.before_step(policy, observation.episode, observation.step)
            action = policy.act(from_wire(observation.observation), self.params)
        except ValueError as err:  # an observation this member cannot act on (wrong size, NaN)
            self.errors += 1
            if self.last_error != str(err):
                self.get_logger().error(f"no action for episode {observation.episode} step {observation.step}: {err}")
            self.last_error = str(err)
            return
        self.state_keeper.stepped(observation.episode, observation.step)
        sec, nanosec = self.stamper.now()
        self.publisher.publish(
            cdr.action_bytes(sec, nanosec, observation.episode, observation.step, self.member, action)
        )
        self.actions += 1

    def run(self) -> bool:
        return serve(self.hot, [self])

    def close(self) -> None:
        self.hot.close()

    # -- status (executor thread) --------------------------------------------------------------
    def report_status(self) -> None:
        self.diagnostics.send([self.status()])

    def status(self) -> DiagnosticStatus:
        """This member's periodic status (its rate since the last one)."""
        count, then = self.rate_mark
        now = time.monotonic_ns()
        self.rate = (self.actions - count) / max((now - then) * 1e-9, 1e-9)
        self.rate_mark = (self.actions, now)
        policy = self.policy
        values = {
            ROLE_KEY: MEMBER,
            **policy_status_values(self.member, self.state),
            "member_name": self.manifest.members[self.member].name,
            "selected": self.selected,
            "sequence": self.sequence,
            "checkpoint": self.checkpoint,
            "sha256": policy.sha256 if policy else "",
            "backend": self.backend,
            "swaps": self.swaps,
            "recurrent": bool(getattr(policy, "recurrent", False)),
            "state_resets": self.state_keeper.resets,
            "actions": self.actions,
            "actions_per_s": round(self.rate, 1),
            "errors": self.errors,
            "last_error": self.last_error,
            "configure_error": self.configure_error,
        }
        state = "selected" if self.selected else "standing by"
        failing = self.errors > self.errors_reported
        self.errors_reported = self.errors
        message = f"member {self.member} {self.state}, {state}, {self.rate:.0f} actions/s"
        return self.diagnostics.status(
            ERROR if failing else OK, message + (f"; failing: {self.last_error}" if failing else ""), values
        )


def serve(hot: HotLoop, members: list[PolicyNode]) -> bool:
    """The control loop of one process: selections to every member, each observation to the selected active one.

    One selection and one observation subscription serve all the process's members. While none of them acts, the
    loop waits on selections alone: observations stay queued in DDS, at no cost to this process but its DDS
    reader's; unless a member keeps observing while standing by (``observe_standing_by``), the subscription is
    dropped then, and made again when one acts. The loop ends when the context shuts down or any member is shut
    down through the lifecycle; False if something failed."""
    selection_sub = hot.subscribe(CommitteeSelection, SELECTION_TOPIC)  # selections come first

    def observations() -> Subscription:
        # Only the newest state matters: best effort, so a lost one does not hold back those after it. As bytes:
        # only the newest is read (nodes/cdr.py), and no rclpy message object is built for it.
        return hot.subscribe(Observation, OBSERVATION_TOPIC, NEWEST, raw=True)

    observe_standing_by = any(m.observe_standing_by for m in members)
    observation_sub = observations() if observe_standing_by else None
    hot.start()
    while hot.ok() and not any(m.finished for m in members):
        acting = [m for m in members if m.selected and m.state == ACTIVE]
        if observation_sub is None and acting:
            observation_sub = observations()
        elif observation_sub is not None and not acting and not observe_standing_by:
            hot.unsubscribe([observation_sub])
            observation_sub = None
        taken, woken = hot.wait(IDLE_WAIT_S, only=None if acting else [selection_sub])
        if woken:
            for member in members:
                member.swap_pending()
        raw: bytes | None = None
        for sub, msg in taken:  # selections first: they were added first
            if sub is selection_sub:
                for member in members:
                    member.take_selection(msg)
            else:
                raw = msg  # only the newest state matters (in real time several may be queued)
        newest = observation_of(raw, members[0]) if raw is not None else None
        if newest is not None:
            for member in members:
                member.latest = newest
                if member.selected and member.state == ACTIVE:
                    member.answer(newest)
    for member in members:
        member.raise_failed_configure()
    return hot.background_error is None


def observation_of(raw: bytes, reporter: Node) -> Any:
    """The Observation in ``raw`` (None, logged, for bytes no reader can read)."""
    try:
        return cdr.decoded(cdr.OBSERVATION, raw, Observation)
    except SampleError as err:
        reporter.get_logger().error(f"an observation that cannot be read: {err}", throttle_duration_sec=5.0)
        return None


def main(argv: list[str] | None = None) -> int:
    return run_node(
        PolicyNode,
        argv,
        "pacman-policy",
        "One committee member: publishes /pacman/action while /pacman/selection selects it.",
    )


if __name__ == "__main__":
    raise SystemExit(main())
