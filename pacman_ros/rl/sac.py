"""Soft Actor-Critic for K committee members at once, as one batched ensemble.

The algorithm is CleanRL's sac_continuous_action (twin critics, Polyak-averaged target critics,
automatic entropy tuning, reparameterised tanh-Gaussian policy), with policies and critics
conditioned on the normalised task parameters appended to the observation. Each member has its
own networks, replay buffer, temperature and optimiser state; nothing is shared between members
except the tensors they are stacked in. Per training step every member takes one env step and
one gradient step, exactly as K separate SAC runs would; what changes is the cost:
  - every layer of every member is one baddbmm (networks.py); the twin critics are one ensemble;
  - one fused Adam step updates all members; target networks move with one foreach lerp;
  - optional bfloat16 matmuls for the hidden layers (float32 parameters, optimiser and outputs),
    with each weight cast once per update;
  - the actor loss backpropagates through a frozen view of the critic (no critic weight grads),
    and the temperature reuses the actor loss's log-probabilities (no extra policy forward);
  - replay sampling is one index_select; no .item() on the update path;
  - on CPU, freed pages stay mapped for the next update (allocator.py: no page faults per update);
  - optionally, task parameters of many numbers (text embeddings) enter the networks as their coordinates
    in the training tasks' span (param_projection.py); checkpoints keep the full input.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from pacman_ros.policy.checkpoint import (
    CheckpointError,
    CheckpointMeta,
    critic_layer_norm,
    read_training_tensors,
    save_member_files,
)
from pacman_ros.rl.allocator import retain_freed_memory
from pacman_ros.rl.ensemble_checkpoint import load_member_into, member_tensors
from pacman_ros.rl.networks import EnsembleActor, EnsembleTwinCritic, Weights
from pacman_ros.rl.param_projection import fold, principal_basis, unfold
from pacman_ros.rl.replay import EnsembleReplay
from pacman_ros.rl.sac_config import SACConfig

MATMUL_DTYPES = {"float32": torch.float32, "bfloat16": torch.bfloat16}


def resolve_matmul_dtype(name: str, device: torch.device) -> torch.dtype:
    """'auto': bfloat16 where the CPU multiplies bf16 natively (AVX512-BF16 / AMX), else float32."""
    if name == "auto":
        native = device.type == "cpu" and torch.ops.mkldnn._is_mkldnn_bf16_supported()
        return torch.bfloat16 if native else torch.float32
    return MATMUL_DTYPES[name]


def resolve_device(name: str) -> torch.device:
    """'auto' picks cuda when torch sees a GPU; anything else is taken as given."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


def _normalisation_std(std: torch.Tensor) -> torch.Tensor:
    """Constant features divide by 1, near-constant ones by at least 0.01 (keeps inputs bounded)."""
    return torch.where(std < 1e-6, torch.ones_like(std), std.clamp(min=1e-2))


class EnsembleSAC:
    """K SAC learners in lock step: act for K envs, store K transitions, update K members."""

    def __init__(
        self,
        k: int,
        obs_dim: int,
        act_dim: int,
        task_params: np.ndarray,
        action_low: np.ndarray,
        action_high: np.ndarray,
        config: SACConfig,
        capacity: int | None = None,
        param_stats: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        """task_params: (n_tasks, param_dim) raw parameters; rows are indexed by the `tasks` given to act/observe.

        param_stats: (mean, std) for normalising task parameters; default: those of task_params (a member
        fine-tuned on one task keeps the statistics it was trained with).
        """
        self.config = cfg = config
        self.device = dev = resolve_device(cfg.device)
        if cfg.threads:
            torch.set_num_threads(cfg.threads)
        if cfg.flush_denormal:
            torch.set_flush_denormal(True)
        if cfg.retain_freed_memory and dev.type == "cpu":
            retain_freed_memory()
        torch.manual_seed(cfg.seed)
        self.generator = torch.Generator(device=dev).manual_seed(cfg.seed)
        self.rng = np.random.default_rng(cfg.seed)
        task_params = np.asarray(task_params, dtype=np.float64).reshape(len(task_params), -1)
        self.k, self.obs_dim, self.act_dim, self.param_dim = k, obs_dim, act_dim, task_params.shape[1]
        self.action_low = np.asarray(action_low, dtype=np.float64).reshape(act_dim)
        self.action_high = np.asarray(action_high, dtype=np.float64).reshape(act_dim)

        # task params normalised with the whole table's statistics (or the given ones), optionally projected
        if param_stats is None:
            pmean, pstd = task_params.mean(0), _normalisation_std(torch.tensor(task_params.std(0))).numpy()
        else:
            pmean, pstd = (np.asarray(v, dtype=np.float64).reshape(self.param_dim) for v in param_stats)
        self.param_mean, self.param_std = pmean, pstd
        normalised = (task_params - pmean) / pstd
        self.param_basis = principal_basis(normalised) if cfg.project_params else None
        inputs = normalised if self.param_basis is None else normalised @ self.param_basis
        self.params_table = torch.tensor(inputs, dtype=torch.float32, device=dev)
        self.input_param_dim = inputs.shape[1]  # what the networks see of the task: param_dim, or r projected
        in_dim = obs_dim + self.input_param_dim

        self.actor = EnsembleActor(
            k, in_dim, act_dim, cfg.hidden, torch.tensor(self.action_low), torch.tensor(self.action_high)
        ).to(dev)
        self.critic = EnsembleTwinCritic(k, in_dim + act_dim, cfg.hidden, cfg.critic_layer_norm).to(dev)
        self.target = EnsembleTwinCritic(k, in_dim + act_dim, cfg.hidden, cfg.critic_layer_norm).to(dev)
        self.target.load_state_dict(self.critic.state_dict())
        self.target.requires_grad_(False)
        self.log_alpha = torch.full((k,), float(np.log(cfg.alpha)), device=dev, requires_grad=cfg.autotune)
        self.target_entropy = -float(act_dim) if cfg.target_entropy is None else cfg.target_entropy
        for net in (self.actor.net, self.critic.net, self.target.net):
            net.compute_dtype = resolve_matmul_dtype(cfg.matmul_dtype, dev)

        fused = True if dev.type in ("cpu", "cuda") else None  # None: torch's default implementation
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=cfg.q_lr, fused=fused)
        groups = [{"params": list(self.actor.parameters()), "lr": cfg.policy_lr}]
        if cfg.autotune:
            groups.append({"params": [self.log_alpha], "lr": cfg.q_lr})
        self.actor_opt = torch.optim.Adam(groups, fused=fused)
        self._critic_params: list[torch.Tensor] = list(self.critic.parameters())
        self._target_params: list[torch.Tensor] = list(self.target.parameters())

        # observation normalisation: from the warm-up data
        self.obs_mean = torch.zeros(k, 1, obs_dim, device=dev)
        self.obs_std = torch.ones(k, 1, obs_dim, device=dev)
        self.normalisation_frozen = not cfg.normalize_obs

        self.replay = EnsembleReplay(k, min(cfg.buffer_size, capacity or cfg.buffer_size), obs_dim, act_dim, dev)
        self.steps = np.zeros(k, dtype=np.int64)  # env steps per member, including those before a resume
        self.updates = 0
        self.policy_ready = False  # True once the policy has been trained (first update or a resume)
        self.losses: dict[str, torch.Tensor] = {}

    # -- inputs ----------------------------------------------------------------------------
    def _inputs(self, obs: torch.Tensor, tasks: torch.Tensor) -> torch.Tensor:
        """(K, B, obs) raw + (K, B) task indices -> (K, B, obs + params) normalised network input."""
        x = (obs - self.obs_mean) / self.obs_std
        if self.input_param_dim == 0:
            return x
        p = self.params_table.index_select(0, tasks.reshape(-1)).view(*tasks.shape, self.input_param_dim)
        return torch.cat((x, p), dim=-1)

    def _freeze_normalisation(self) -> None:
        obs = self.replay.observations()
        self.obs_mean = obs.mean(1, keepdim=True)
        self.obs_std = _normalisation_std(obs.std(1, keepdim=True))
        self.normalisation_frozen = True

    # -- acting ----------------------------------------------------------------------------
    def random_actions(self) -> np.ndarray:
        """(K, act) uniform in the action bounds: the warm-up policy."""
        return self.rng.uniform(self.action_low, self.action_high, size=(self.k, self.act_dim))

    @torch.no_grad()
    def act(self, obs: np.ndarray, tasks: np.ndarray, deterministic: bool = False) -> np.ndarray:
        """(K, obs) observations and (K,) task indices -> (K, act) actions, one per member."""
        o = torch.as_tensor(obs, dtype=torch.float32, device=self.device).view(self.k, 1, self.obs_dim)
        t = torch.as_tensor(tasks, dtype=torch.long, device=self.device).view(self.k, 1)
        x = self._inputs(o, t)
        w = self.actor.net.weights(frozen=True, compute_dtype=torch.float32)  # one row per member: casts cost more
        a = self.actor.deterministic(x, w) if deterministic else self.actor.sample(x, w)[0]
        return a.view(self.k, self.act_dim).cpu().numpy().astype(np.float64)

    def explore(self, obs: np.ndarray, tasks: np.ndarray) -> np.ndarray:
        """Training-time actions: random during warm-up, then sampled from each member's policy."""
        if not self.policy_ready:
            return self.random_actions()
        return self.act(obs, tasks)

    def observe(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        actions: np.ndarray,
        rewards: np.ndarray,
        terminated: np.ndarray,
        tasks: np.ndarray,
    ) -> None:
        """Store one transition per member; count the env steps."""
        self.replay.add(obs, next_obs, actions, rewards, terminated, tasks)
        self.steps += 1

    @property
    def ready(self) -> bool:
        """Updates start once every buffer holds learning_starts transitions (after a resume from checkpoints
        alone too: a member refills its buffer with its own policy first; an exact resume brings it back)."""
        return self.replay.size >= min(self.config.learning_starts, self.replay.capacity)

    # -- learning --------------------------------------------------------------------------
    def _critic_loss(
        self,
        x: torch.Tensor,
        nx: torch.Tensor,
        actions: torch.Tensor,
        rewards: torch.Tensor,
        terminated: torch.Tensor,
        alpha: torch.Tensor,
        actor_w: Weights,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Soft TD loss of both critics of every member, (K,): per member the batch mean, summed over both
        critics (CleanRL's qf1_loss + qf2_loss); the update sums it over members, so each member's gradient is
        exactly what its own SAC run would compute. Also each member's mean Q of the batch (for the log)."""
        with torch.no_grad():
            next_a, next_logp = self.actor.sample(nx, actor_w)
            q_next = self.target(torch.cat((nx, next_a), -1)).amin(0) - alpha * next_logp
            y = rewards + self.config.gamma * (1.0 - terminated) * q_next
        q = self.critic(torch.cat((x, actions), -1))
        return (q - y).pow(2).mean(-1).sum(0), q.detach().mean((0, 2))

    def _actor_loss(
        self, x: torch.Tensor, alpha: torch.Tensor, actor_w: Weights
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Policy loss per member, (K,), through a frozen view of the critics (no critic weight gradients), the
        temperature loss on the same log-probabilities (no extra policy pass), and each member's batch entropy
        estimate."""
        pi, logp = self.actor.sample(x, actor_w)
        q_pi = self.critic(torch.cat((x, pi), -1), self.critic.net.weights(frozen=True)).amin(0)
        actor_loss = (alpha * logp - q_pi).mean(-1)
        alpha_loss = -(self.log_alpha.exp() * (logp.detach() + self.target_entropy).mean(-1)).sum()
        return actor_loss, alpha_loss, -logp.detach().mean(-1)

    def update(self) -> None:
        """One gradient step for every member: critics, then actor and temperature, then targets."""
        cfg = self.config
        if not self.normalisation_frozen:
            self._freeze_normalisation()
        b = self.replay.sample(cfg.batch_size, self.generator)
        x, nx = self._inputs(b.obs, b.tasks), self._inputs(b.next_obs, b.tasks)
        alpha = self.log_alpha.detach().exp().view(self.k, 1)
        actor_w = self.actor.net.weights()  # cast once, used by the target's and the loss's policy passes

        q_loss, q_mean = self._critic_loss(x, nx, b.actions, b.rewards, b.terminated, alpha, actor_w)
        self.critic_opt.zero_grad(set_to_none=True)
        q_loss.sum().backward()
        self.critic_opt.step()

        actor_loss, alpha_loss, entropy = self._actor_loss(x, alpha, actor_w)
        self.actor_opt.zero_grad(set_to_none=True)
        (actor_loss.sum() + alpha_loss if cfg.autotune else actor_loss.sum()).backward()
        self.actor_opt.step()

        with torch.no_grad():
            torch._foreach_lerp_(self._target_params, self._critic_params, cfg.tau)
        self.updates += 1
        self.policy_ready = True
        self.losses = {"critic_loss": q_loss.detach(), "actor_loss": actor_loss.detach(), "q_mean": q_mean,
                       "entropy": entropy}  # fmt: skip

    def member_metrics(self) -> dict[str, np.ndarray]:
        """Per member, (K,) each: the last update's critic and actor loss, mean Q and entropy, and the temperature
        (empty before the first update). Syncs with the device, so the loop calls it rarely."""
        if not self.losses:
            return {}
        out = {name: v.cpu().numpy() for name, v in self.losses.items()}
        out["alpha"] = self.log_alpha.detach().exp().cpu().numpy()
        return out

    # -- checkpoints -----------------------------------------------------------------------
    def member_meta(self, k: int, family: str) -> CheckpointMeta:
        return CheckpointMeta(
            family=family,
            obs_dim=self.obs_dim,
            act_dim=self.act_dim,
            param_dim=self.param_dim,
            hidden=tuple(self.config.hidden),
            steps=int(self.steps[k]),
            obs_mean=tuple(self.obs_mean[k, 0].double().cpu().tolist()),
            obs_std=tuple(self.obs_std[k, 0].double().cpu().tolist()),
            param_mean=tuple(float(v) for v in self.param_mean),
            param_std=tuple(float(v) for v in self.param_std),
            action_low=tuple(self.action_low.tolist()),
            action_high=tuple(self.action_high.tolist()),
        )

    def save_member(self, k: int, path: str | Path, family: str, training_state: bool = True) -> Path:
        """Member k as a checkpoint; training_state adds the training-state file beside it (critics, targets and
        temperature, for resuming and fine-tuning)."""
        extra = (self.critic, self.target, self.log_alpha) if training_state else (None, None, None)
        tensors = member_tensors(self.actor, k, *extra)
        if self.param_basis is not None:
            tensors = fold(tensors, self.param_basis, self.obs_dim)
        return save_member_files(path, self.member_meta(k, family), tensors)

    def load_member(self, k: int, path: str | Path, family: str) -> CheckpointMeta:
        """Resume member k from its checkpoint and its training state (CheckpointError if they do not fit).

        Weights, temperature, normalisation and step count come back (the critics only with a training state);
        the replay buffer and Adam moments do not (they are not saved), so the member refills its buffer with
        its own policy before updating.
        """
        meta, tensors, _ = read_training_tensors(
            path, family=family, obs_dim=self.obs_dim, act_dim=self.act_dim, param_dim=self.param_dim
        )
        if meta.hidden != tuple(self.config.hidden):
            raise CheckpointError(
                f"{path}: hidden {list(meta.hidden)} differs from the config's {list(self.config.hidden)}"
            )
        if not (np.allclose(meta.param_mean, self.param_mean) and np.allclose(meta.param_std, self.param_std)):
            raise CheckpointError(
                f"{path}: trained with other task-parameter normalisation than this learner's "
                "(pass param_stats from the checkpoint)"
            )
        has_train = "train.log_alpha" in tensors
        if has_train and critic_layer_norm(tensors) != self.config.critic_layer_norm:
            raise CheckpointError(
                f"{path}: its critics were trained with critic_layer_norm={critic_layer_norm(tensors)}, "
                f"this learner has {self.config.critic_layer_norm}"
            )
        if self.param_basis is not None:
            tensors = unfold(tensors, self.param_basis, self.obs_dim)
        load_member_into(
            tensors, k, self.actor, *((self.critic, self.target, self.log_alpha) if has_train else (None, None, None))
        )
        with torch.no_grad():
            self.obs_mean[k, 0] = torch.tensor(meta.obs_mean, dtype=torch.float32)
            self.obs_std[k, 0] = torch.tensor(meta.obs_std, dtype=torch.float32)
        self.normalisation_frozen = True
        self.steps[k] = meta.steps
        self.policy_ready = True  # a resumed member acts with its policy, not random actions
        return meta
