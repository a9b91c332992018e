"""One MuJoCo environment per family behind one interface: the simulator of the sim node and of training (no ROS).

``TaskEnv`` adds to a raw Gymnasium / Meta-World environment what the deployment needs: the task it
runs (changeable on the live environment), the family's reward and episode length, seeding of
everything from one seed, ``info["success"]`` and ``info["task_id"]`` on every step, and the robot's
joints for sensor_msgs/JointState. Families that command a velocity also report what the robot did:
``info[TASK_VELOCITY]`` (m/s), HalfCheetah's forward velocity, Humanoid's centre-of-mass velocity along
its commanded direction; evaluation averages it, so a score says how fast, not only how well.

Simulator faults. When the state goes bad (NaN, inf or beyond 1e10 in qpos, qvel or qacc), MuJoCo
counts a warning and silently resets the model to its initial pose, so the step returns finite numbers
from a teleported robot. ``step()`` looks for that, and for a non-finite observation or reward. When it
finds one it ends the episode: ``truncated=True``, and ``info["fault"]`` holds a one-line reason. The
key is present only on that step. As after any episode end, ``step()`` then raises until ``reset()``.
A consumer (the sim node) must check ``"fault" in info``. Checking the observation for finiteness
cannot see MuJoCo's reset.
"""

from __future__ import annotations

import importlib
import math
from typing import Any, SupportsFloat, cast

import gymnasium
import mujoco
import numpy as np
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv
from gymnasium.spaces import Box

from pacman_ros.tasks.family import DescriptorError, Task, TaskFamily
from pacman_ros.tasks.registry import get_family

TASK_VELOCITY = "task_velocity"  # info key: the measured velocity a task commands (m/s), where it commands one

# Joints that JointState can carry: one scalar position each. Free and ball joints (a floating base, a
# loose object) have 7 or 4 position values and are left out.
_SCALAR_JOINTS = (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)

# MuJoCo's instability warnings -> the state vector each one checks. Every MuJoCo reset (its auto-reset
# and the env's reset()) clears the counters, so at the start of an episode they are zero. A step that
# leaves one nonzero hit an instability: a before/after count would miss a repeat, which reads 1 -> 1.
_UNSTABLE = {
    mujoco.mjtWarning.mjWARN_BADQPOS: "qpos",
    mujoco.mjtWarning.mjWARN_BADQVEL: "qvel",
    mujoco.mjtWarning.mjWARN_BADQACC: "qacc",
}
_BADQPOS, _BADQVEL, _BADQACC = (int(w) for w in _UNSTABLE)
_STATE_SPEC = int(mujoco.mjtState.mjSTATE_INTEGRATION)  # everything the next mj_step reads


class TaskEnv(gymnasium.Wrapper):
    """A family's environment running one task; subclasses give the family's reward and task switch."""

    def __init__(self, env: gymnasium.Env, family: TaskFamily, task: Task, seed: int | None = None) -> None:
        super().__init__(env)
        self.family = family
        self.task = family.check_task(task)
        self._seed = seed
        self._used_seed = False
        self._elapsed = 0
        self._needs_reset = True
        inner = env.observation_space
        assert isinstance(inner, Box)
        self.observation_space = Box(inner.low.astype(np.float64), inner.high.astype(np.float64), dtype=np.float64)
        self.action_space = env.action_space
        if seed is not None:
            self.action_space.seed(seed)
        self._joint_index: tuple[int, list[str], np.ndarray, np.ndarray] | None = None
        self._warnings: tuple[mujoco.MjData, np.ndarray] | None = None  # a live view of data.warning.number

    # -- the family-specific part -------------------------------------------------------------
    def _apply_task(self, task: Task) -> bool:
        """Reconfigure the live simulator for an already-validated task; True if it needs a reset."""
        raise NotImplementedError

    def _task_reward(self, action: np.ndarray, reward: float, info: dict[str, Any]) -> float:
        """The family's reward for the step just taken (the raw environment's reward by default)."""
        return reward

    def _reset_inner(self, seed: int | None, options: dict[str, Any] | None) -> tuple[np.ndarray, dict[str, Any]]:
        return self.env.reset(seed=seed, options=options)

    # -- the common part ----------------------------------------------------------------------
    def set_task(self, task: Task) -> bool:
        """Switch the live environment to another task of its family; True if reset() must come before step().

        A task that is not valid for the family raises DescriptorError and leaves the running task as it was.
        """
        task = self.family.check_task(task)
        needs_reset = self._apply_task(task)
        self.task = task
        if needs_reset:
            self._needs_reset = True
        return needs_reset

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode of the current task; the first reset without a seed uses make_env's seed."""
        if seed is None and not self._used_seed:
            seed = self._seed
        self._used_seed = True
        obs, info = self._reset_inner(seed, options)
        self._elapsed = 0
        self._needs_reset = False
        info = dict(info)
        info["task_id"] = self.task.task_id
        return np.asarray(obs, dtype=np.float64).copy(), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """One step with the family's reward; truncates at the family's episode length or on a simulator fault."""
        if self._needs_reset:
            raise RuntimeError(
                "reset() must be called before step(): the environment is new, its episode ended, "
                "or set_task() switched it to a task that needs a reset"
            )
        # The raw environments return a new observation array and info dict at every step: no copies needed.
        obs, reward, terminated, truncated, info = self.env.step(action)
        reward = self._task_reward(np.asarray(action, dtype=np.float64), float(reward), info)
        self._elapsed += 1
        truncated = bool(truncated) or self._elapsed >= self.family.max_episode_steps
        terminated = bool(terminated)
        info["success"] = bool(info.get("success", False)) if self.family.has_success else False
        info["task_id"] = self.task.task_id
        counts = self._warning_counts()
        if (
            counts[_BADQPOS]
            or counts[_BADQVEL]
            or counts[_BADQACC]
            or not math.isfinite(reward)
            or not np.isfinite(obs).all()
        ):
            info["fault"] = self._fault(counts, obs, reward)
            truncated = True
        if terminated or truncated:
            self._needs_reset = True
        return np.asarray(obs, dtype=np.float64), reward, terminated, truncated, info

    def _warning_counts(self) -> np.ndarray:
        """MuJoCo's warning counters of the current model, a live view (kept: reading them afresh costs 5 us)."""
        data = self.mujoco_env.data
        if self._warnings is None or self._warnings[0] is not data:
            self._warnings = (data, data.warning.number)
        return self._warnings[1]

    def _fault(self, counts: np.ndarray, obs: np.ndarray, reward: float) -> str:
        """Why the step just taken cannot be trusted, in one line."""
        for warning, vector in _UNSTABLE.items():
            if counts[int(warning)]:
                index = self.mujoco_env.data.warning[warning].lastinfo
                return (
                    f"simulator unstable: MuJoCo found NaN, inf or a value beyond 1e10 in {vector}[{index}] "
                    f"({warning.name}) and reset the model to its initial pose"
                )
        if not math.isfinite(reward):
            return f"simulator fault: the reward is {reward}"
        return f"simulator fault: the observation holds {int(np.sum(~np.isfinite(obs)))} NaN or inf value(s)"

    # -- exact resume ---------------------------------------------------------------------------
    def snapshot(self) -> tuple[dict[str, Any], np.ndarray]:
        """The running episode as (JSON-able fields, MuJoCo integration state), for a bit-exact resume.

        The MuJoCo state is mjSTATE_INTEGRATION (time, qpos, qvel, act, warm-start, ...), so the next step
        computes what it would have computed; the fields hold the episode counters and the reset RNG.
        Bit for bit where the step reads only that state (HalfCheetah, tested; Meta-World adds its
        Python-side episode state, metaworld_mt50.py). Not captured: quantities MuJoCo derived in the
        previous step (xpos, sensors: Humanoid's centre of mass reads one before it steps): there a resume
        continues, but not bit for bit. restore() deliberately does not call mj_forward: it
        leaves a trace in the data that the next mj_step reads, and the physics then drift apart (measured).
        """
        env = self.mujoco_env
        state = np.empty(mujoco.mj_stateSize(env.model, _STATE_SPEC))
        mujoco.mj_getState(env.model, env.data, state, _STATE_SPEC)
        fields = {
            "task_id": self.task.task_id,
            "elapsed": self._elapsed,
            "needs_reset": self._needs_reset,
            "used_seed": self._used_seed,
            "np_random": env.np_random.bit_generator.state,
        }
        return fields, state

    def restore(self, fields: dict[str, Any], state: np.ndarray) -> None:
        """Inverse of snapshot() on an env of the same family already running the snapshot's task."""
        env = self.mujoco_env
        if self.task.task_id != fields["task_id"]:
            raise ValueError(f"snapshot of task {fields['task_id']} restored into an env running {self.task.task_id}")
        mujoco.mj_setState(env.model, env.data, np.ascontiguousarray(state, dtype=np.float64), _STATE_SPEC)
        self._elapsed, self._needs_reset = int(fields["elapsed"]), bool(fields["needs_reset"])
        self._used_seed = bool(fields["used_seed"])
        env.np_random.bit_generator.state = fields["np_random"]

    @property
    def mujoco_env(self) -> MujocoEnv:
        """The raw MuJoCo environment being stepped (for Meta-World, the current task's)."""
        return cast(MujocoEnv, self.env.unwrapped)

    @property
    def elapsed_steps(self) -> int:
        """Steps taken in the current episode."""
        return self._elapsed

    def _joints(self) -> tuple[list[str], np.ndarray, np.ndarray]:
        """Names and qpos/qvel addresses of the current model's scalar joints, cached per model."""
        model = self.mujoco_env.model
        if self._joint_index is None or self._joint_index[0] != id(model):
            ids = [j for j in range(model.njnt) if model.jnt_type[j] in _SCALAR_JOINTS]
            names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint_{j}" for j in ids]
            self._joint_index = (id(model), names, model.jnt_qposadr[ids].copy(), model.jnt_dofadr[ids].copy())
        _, names, qpos_adr, dof_adr = self._joint_index
        return names, qpos_adr, dof_adr

    def joint_names(self) -> list[str]:
        """Hinge and slide joints of the simulated robot and scene (what sensor_msgs/JointState can carry)."""
        return list(self._joints()[0])

    def joint_positions(self) -> np.ndarray:
        """Positions of joint_names(), radians or metres, float64."""
        _, qpos_adr, _ = self._joints()
        return np.array(self.mujoco_env.data.qpos[qpos_adr], dtype=np.float64)

    def joint_velocities(self) -> np.ndarray:
        """Velocities of joint_names(), rad/s or m/s, float64."""
        _, _, dof_adr = self._joints()
        return np.array(self.mujoco_env.data.qvel[dof_adr], dtype=np.float64)


def make_env(family: str | TaskFamily, task: Task | None = None, seed: int | None = None) -> TaskEnv:
    """The environment of a family (by name or instance) running ``task`` (default: the first training task)."""
    fam = get_family(family) if isinstance(family, str) else family
    task = fam.tasks("train")[0] if task is None else fam.check_task(task)
    # The family names its environment class; imported on first use (Meta-World takes a while to import).
    # A plugin's class that cannot be imported is a refusal naming it, not a traceback from deep inside.
    module_name, _, class_name = fam.env_class.partition(":")
    try:
        env_cls = getattr(importlib.import_module(module_name), class_name)
    except (ImportError, AttributeError) as err:
        raise DescriptorError(
            f"task family {fam.name!r}: its environment class {fam.env_class!r} cannot be loaded: {err}"
        ) from None
    return env_cls(fam, task, seed=seed)
