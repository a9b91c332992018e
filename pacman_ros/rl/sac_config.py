"""The SAC settings, written once: every field with its default, its documentation and its check.

pacman-train's and pacman-eval's flags (tools/sac_flags.py) and the experiment spec's `sac:` section
(experiments/spec.py) are generated from these fields, so none is copied by hand. A field's metadata says
    help        what it does (the flag's help, docs/training.md)
    check       a function of the value that returns the reason it is refused, or None
    choices     the values a string field takes (its check then refuses any other)
    experiment  True: an experiment spec may set it (the rest is fixed by the harness, or CleanRL's default)
No torch here: a command can print its flags, or refuse a setting, without loading it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any

MATMUL_DTYPE_NAMES = ("float32", "bfloat16", "auto")
DEVICES = ("cpu", "cuda", "auto")
FINETUNE_LEARNING_STARTS = 1000  # random-action steps a fine-tuning (or a run from scratch) warms up on, at most


class ConfigError(ValueError):
    """A SAC setting out of range; ``field`` names it."""

    def __init__(self, field_name: str, message: str) -> None:
        super().__init__(f"{field_name}: {message}")
        self.field = field_name
        self.reason = message


Check = Callable[[Any], str | None]  # a value -> why it is refused, or None


def _at_least(low: float) -> Check:
    return lambda v: None if v >= low else f"expected a value >= {low:g}; got {v}"


def _above(low: float, high: float | None = None) -> Check:
    def check(v: Any) -> str | None:
        if v > low and (high is None or v <= high):
            return None
        within = f"in ({low:g}, {high:g}]" if high is not None else f"> {low:g}"
        return f"expected a value {within}; got {v}"

    return check


def _widths(v: tuple[int, ...]) -> str | None:
    return None if v and min(v) >= 1 else f"expected positive layer widths like 256,256; got {list(v)}"


def _one_of(names: tuple[str, ...]) -> Check:
    return lambda v: None if v in names else f"expected one of {', '.join(names)}; got {v!r}"


def _device(v: str) -> str | None:
    return None if v in DEVICES or v.startswith("cuda:") else f"expected cpu, cuda[:n] or auto; got {v!r}"


def _setting(
    default: Any, help: str, check: Check | None = None, experiment: bool = False, choices: tuple[str, ...] = ()
) -> Any:
    if choices:
        check = _one_of(choices)
    return field(default=default, metadata={"help": help, "check": check, "experiment": experiment,
                                            "choices": choices})  # fmt: skip


@dataclass
class SACConfig:
    """SAC hyper-parameters: CleanRL's defaults unless the help says "ours"."""

    hidden: tuple[int, ...] = _setting((256, 256), "hidden widths of the actor and of each critic", _widths, True)
    batch_size: int = _setting(256, "transitions per member per gradient step", _at_least(1), True)
    buffer_size: int = _setting(1_000_000, "replay capacity per member (capped at the steps trained)", _at_least(1))
    gamma: float = _setting(0.99, "discount factor", _above(0.0, 1.0))
    tau: float = _setting(0.005, "Polyak rate of the target critics", _above(0.0, 1.0))
    policy_lr: float = _setting(3e-4, "actor Adam learning rate", _above(0.0))
    q_lr: float = _setting(1e-3, "critic and temperature Adam learning rate", _above(0.0))
    learning_starts: int = _setting(
        5000, "env steps per member with uniform random actions before any update", _at_least(1), True
    )
    alpha: float = _setting(0.2, "entropy temperature: the start value when autotune, else fixed", _above(0.0))
    autotune: bool = _setting(True, "learn the temperature so the policy entropy tracks target_entropy")
    target_entropy: float | None = _setting(None, "the entropy the temperature tracks (None: -act_dim, CleanRL)")
    normalize_obs: bool = _setting(True, "observation mean/std taken from the warm-up data, then frozen (ours)")
    critic_layer_norm: bool = _setting(
        False,
        "layer-normalise the critics' hidden layers (RLPD, Ball et al. 2023); the deployed actor is unchanged (ours)",
        experiment=True,
    )
    project_params: bool = _setting(
        False,
        "networks see the task parameters' coordinates in the span of the training tasks' (param_projection.py): a "
        "3072-d text embedding then costs what n_tasks numbers do; checkpoints keep the full input (ours)",
        experiment=True,
    )
    matmul_dtype: str = _setting(
        "float32",
        "hidden-layer matmul precision, float32 on every machine by default. bfloat16 (opt-in): hidden layers "
        "multiply in bf16 (AMX, AVX512-BF16), parameters, optimiser, output layers and losses stay float32. auto "
        "(opt-in): bf16 where the CPU has native bf16, so two machines train differently; the trainer reports what "
        "it used (ours)",
        experiment=True,
        choices=MATMUL_DTYPE_NAMES,
    )
    device: str = _setting("cpu", "cpu, cuda[:n], or auto (cuda when available)", _device)
    threads: int = _setting(0, "torch intra-op threads for CPU work (0: torch's choice)", _at_least(0))
    flush_denormal: bool = _setting(
        True,
        "CPU: flush denormal floats to zero, process-wide like threads (measured 11.2-11.9 -> 9.8-9.9 ms per K=3 "
        "update; values below 1e-38) (ours)",
    )
    retain_freed_memory: bool = _setting(
        True,
        "CPU: glibc keeps the pages an update frees for the next one (allocator.py), process-wide like threads: "
        "a learner whose updates page-faulted 750-2,070 times each took 0.82x (float32) and 0.74x (bfloat16) the "
        "time; the MALLOC_MMAP_THRESHOLD_ and MALLOC_TRIM_THRESHOLD_ variables, where set, win (ours)",
    )
    seed: int = _setting(
        0,
        "the run's one seed (run_config): the cover method, the environments, torch (networks, sampling) and the "
        "warm-up actions",
    )

    def __post_init__(self) -> None:
        for f in fields(self):
            check = f.metadata["check"]
            reason = check(getattr(self, f.name)) if check is not None else None
            if reason is not None:
                raise ConfigError(f.name, reason)


def run_config(config: SACConfig | None, seed: int | None = None, **defaults: Any) -> SACConfig:
    """The settings a run trains with, and in them its one seed (``SACConfig.seed``): ``config``, or, where none
    is given, ``defaults`` seeded with ``seed`` (0 when None). ``seed`` beside a config must be the config's:
    the cover and the environments would follow one seed and torch the other, so another is refused."""
    if config is None:
        return SACConfig(**defaults, seed=0 if seed is None else seed)
    if seed is not None and seed != config.seed:
        raise ConfigError("seed", f"the run's seed is {seed} but its SAC settings' is {config.seed}: give it once")
    return config


def experiment_fields() -> list[Any]:
    """The fields an experiment spec's `sac:` section may set, in declaration order."""
    return [f for f in fields(SACConfig) if f.metadata["experiment"]]


def finetune_learning_starts(steps: int, learning_starts: int = FINETUNE_LEARNING_STARTS) -> int:
    """A fine-tuning, or a run from scratch, of ``steps`` env steps warms up on at most half of them."""
    return max(min(learning_starts, steps // 2), 1)
