"""An experiment spec: which arms (cover methods) to compare, over which seeds, on what budget.

    family: halfcheetah_vel
    seeds: [0, 1]
    steps: 600                       # env steps per trial, all members together
    arms:
      - {name: pacman, method: gia, k: 2, epsilon: 0.8}
      - {name: single, method: single}
      - {name: pacman_cpu, method: gia, k: 2, epsilon: 0.8, cpu_seconds_of: single}  # single's CPU seconds
    evaluation: {episodes: 1, max_tasks: 4}
    few_shot: {tasks: 2, shots: 1, finetune_steps: [100], episodes: 1}

Every field is checked before anything runs; a bad one raises SpecError naming it (docs/experiments.md
lists them all). The spec is read with yaml.safe_load and holds plain values only, so the whole spec
travels to the Ray workers as a dict.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, get_type_hints

import yaml

from pacman_ros.committee import METHODS
from pacman_ros.committee.cover import NORMS
from pacman_ros.rl.sac_config import ConfigError, SACConfig, experiment_fields
from pacman_ros.tasks.family import TASK_SPLITS
from pacman_ros.tasks.registry import get_family

SINGLE = "single"  # the arm method that trains one multi-task policy on all training tasks (K=1)
ARM_METHODS = (*METHODS, SINGLE)
SCRATCH = "scratch"  # the few-shot baseline: SAC from scratch on each few-shot task (not an arm)


class SpecError(ValueError):
    """A spec field that is missing, mistyped or out of range; the message starts with the field."""

    def __init__(self, field_name: str, message: str) -> None:
        super().__init__(f"field '{field_name}': {message}")
        self.field = field_name


@dataclass(frozen=True)
class ArmSpec:
    """One way of building the committee; every seed of the spec trains one trial of it."""

    name: str  # unique label in results and plots (also the trial directory's prefix)
    method: str  # a cover method (gia, gea, gradient, kmeans) or "single" (K=1 on all training tasks)
    k: int = 1  # committee size (1 for "single")
    epsilon: float = 0.0  # cover radius (for "single": computed, the smallest ball holding every training task)
    steps: int | None = None  # env steps of this arm's trials, all members together (None: the spec's steps)
    cpu_seconds: float | None = None  # instead of a step budget: train until the trial's training process has
    # used this many CPU seconds (its torch threads fixed by cpus_per_trial), each member at most `steps` steps
    cpu_seconds_of: str | None = None  # instead of a step budget: as many CPU seconds as this (step-budgeted,
    # earlier) arm's trial at the same seed used: equal compute, measured rather than assumed

    @property
    def cpu_budget(self) -> bool:
        """Whether the arm trains on CPU seconds (the spec's steps then only cap each member)."""
        return self.cpu_seconds is not None or self.cpu_seconds_of is not None


def default_sac() -> dict[str, Any]:
    """The spec's sac section when it sets nothing: SACConfig's defaults of the fields a spec may set."""
    return {f.name: f.default for f in experiment_fields()}


@dataclass(frozen=True)
class EvalSpec:
    """Zero-shot evaluation of every trained trial: the selector's member and the oracle (best member)."""

    episodes: int = 5  # evaluation episodes per member and task
    splits: tuple[str, ...] = TASK_SPLITS  # which task splits to score
    max_tasks: int | None = None  # score only the first N tasks of each split (None: all)


@dataclass(frozen=True)
class FewShotSpec:
    """Few-shot adaptation: keep the best member after `shots` episodes, fine-tune it, score before/after."""

    tasks: int = 5  # the first N held-out (test) tasks
    task_ids: tuple[str, ...] = ()  # further tasks, e.g. ones outside every cover (out-of-cover)
    shots: int = 3  # trial episodes per member to pick the best
    finetune_steps: tuple[int, ...] = (5000,)  # fine-tuning budgets M, each a point of the few-shot curve
    episodes: int = 5  # evaluation episodes before and after fine-tuning
    learning_starts: int = 1000  # random-action steps of a fine-tuning (and of SAC from scratch)
    scratch: bool = True  # also train SAC from scratch for M steps on each task (the baseline)


@dataclass(frozen=True)
class ExperimentSpec:
    """The whole comparison: arms x seeds trials, each evaluated the same way."""

    family: str  # task family registry name
    arms: tuple[ArmSpec, ...]  # the committees to compare
    seeds: tuple[int, ...]  # one trial per arm and seed
    steps: int  # env steps per trial, all members together (a K-member committee: steps // K per member)
    norm: str = "linf"  # cover distance
    sac: dict[str, Any] = field(default_factory=default_sac)  # SACConfig fields an experiment may set (sac_config.py)
    evaluation: EvalSpec = field(default_factory=EvalSpec)
    few_shot: FewShotSpec | None = None  # None: no few-shot stage
    save_every: int = 0  # checkpoint + resume state interval in steps per member (0: pacman-train's default)
    cpus_per_trial: int = 1  # CPUs each trial asks Ray for (its torch threads too)
    max_retries: int = 3  # Ray retries of a trial whose worker died; each retry resumes from the last save

    def trial_steps(self, arm: ArmSpec) -> int:
        """Env steps of one trial of ``arm``, all members together (for a CPU budget: the most it may take)."""
        return self.member_steps(arm) * arm.k if arm.cpu_budget else self.steps if arm.steps is None else arm.steps

    def member_steps(self, arm: ArmSpec) -> int:
        """Env steps per member: the trial budget split evenly over the members. Under a CPU budget each member
        may take at most the spec's steps (what a K=1 policy takes in all)."""
        return self.steps if arm.cpu_budget else self.trial_steps(arm) // arm.k

    def to_doc(self) -> dict[str, Any]:
        """Plain values (lists, dicts, numbers, strings): what results.json and the Ray workers get."""
        return asdict(self)


def _get(doc: dict, name: str, kind: type | tuple[type, ...], where: str, default: Any = ...) -> Any:
    if name not in doc:
        if default is ...:
            raise SpecError(f"{where}{name}", "is required")
        return default
    value = doc[name]
    if isinstance(value, bool) and kind is not bool and bool not in (kind if isinstance(kind, tuple) else (kind,)):
        raise SpecError(f"{where}{name}", f"expected {_kind_name(kind)}; got {value!r}")
    if not isinstance(value, kind):
        raise SpecError(f"{where}{name}", f"expected {_kind_name(kind)}; got {value!r}")
    return value


def _kind_name(kind: type | tuple[type, ...]) -> str:
    kinds = kind if isinstance(kind, tuple) else (kind,)
    return " or ".join({int: "an integer", float: "a number", str: "a string", bool: "true/false",
                        list: "a list", dict: "a mapping", type(None): "null"}[k] for k in kinds)  # fmt: skip


def _positive(value: int, name: str, minimum: int = 1) -> int:
    if value < minimum:
        raise SpecError(name, f"expected an integer >= {minimum}; got {value}")
    return value


def _no_unknown(doc: dict, known: type, where: str) -> None:
    names = {f for f in known.__dataclass_fields__}  # type: ignore[attr-defined]
    unknown = sorted(set(doc) - names)
    if unknown:
        raise SpecError(f"{where}{unknown[0]}", f"unknown field (known: {', '.join(sorted(names))})")


def _int_list(doc: dict, name: str, where: str, default: Any = ...) -> tuple[int, ...]:
    values = _get(doc, name, list, where, default)
    if not values or not all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        raise SpecError(f"{where}{name}", f"expected a non-empty list of integers; got {values!r}")
    return tuple(values)


def _arm(doc: object, i: int) -> ArmSpec:
    where = f"arms[{i}]."
    if not isinstance(doc, dict):
        raise SpecError(f"arms[{i}]", f"expected a mapping with name and method; got {doc!r}")
    _no_unknown(doc, ArmSpec, where)
    name = _get(doc, "name", str, where)
    method = _get(doc, "method", str, where)
    steps = None if doc.get("steps") is None else _positive(_get(doc, "steps", int, where), f"{where}steps")
    budget = _cpu_budget(doc, where, steps)
    if method not in ARM_METHODS:
        raise SpecError(f"{where}method", f"expected one of {', '.join(ARM_METHODS)}; got {method!r}")
    if method == SINGLE:
        if "k" in doc or "epsilon" in doc:
            raise SpecError(
                f"{where}k", "a 'single' arm has K=1 and covers every training task: leave k and epsilon out"
            )
        return ArmSpec(name, method, steps=steps, **budget)
    k = _positive(_get(doc, "k", int, where), f"{where}k")
    epsilon = float(_get(doc, "epsilon", (int, float), where))
    if not math.isfinite(epsilon) or epsilon <= 0:
        raise SpecError(f"{where}epsilon", f"expected a finite number > 0; got {epsilon}")
    return ArmSpec(name, method, k, epsilon, steps, **budget)


def _cpu_budget(doc: dict, where: str, steps: int | None) -> dict[str, Any]:
    """An arm's CPU budget fields: at most one budget of any kind, and a CPU budget above zero."""
    given = [f for f in ("steps", "cpu_seconds", "cpu_seconds_of") if doc.get(f) is not None]
    if len(given) > 1:
        raise SpecError(
            f"{where}{given[1]}", f"an arm has one budget: {' and '.join(given)} both given (leave one out)"
        )
    seconds = _get(doc, "cpu_seconds", (int, float, type(None)), where, None)
    if seconds is not None and not (math.isfinite(seconds) and seconds > 0):
        raise SpecError(f"{where}cpu_seconds", f"expected a number of CPU seconds > 0; got {seconds}")
    of = _get(doc, "cpu_seconds_of", (str, type(None)), where, None)
    return {"cpu_seconds": None if seconds is None else float(seconds), "cpu_seconds_of": of}


def _section(doc: dict, name: str) -> dict | None:
    return _get(doc, name, (dict, type(None)), "", None)


def parse_spec(doc: object) -> ExperimentSpec:
    """Validate a loaded YAML document; SpecError names the first bad field."""
    if not isinstance(doc, dict):
        raise SpecError("<top>", f"expected a mapping of fields; got {type(doc).__name__}")
    _no_unknown(doc, ExperimentSpec, "")
    family = _get(doc, "family", str, "")
    try:
        fam = get_family(family)
    except (KeyError, ValueError) as err:
        raise SpecError("family", str(err)) from None
    raw_arms = _get(doc, "arms", list, "")
    if not raw_arms:
        raise SpecError("arms", "expected at least one arm")
    arms = tuple(_arm(a, i) for i, a in enumerate(raw_arms))
    names = [a.name for a in arms]
    if len(set(names)) != len(names) or SCRATCH in names:
        raise SpecError("arms", f"arm names must be distinct and not {SCRATCH!r}; got {names}")
    seeds = _int_list(doc, "seeds", "")
    if len(set(seeds)) != len(seeds):
        raise SpecError("seeds", f"expected distinct seeds; got {list(seeds)}")
    steps = _positive(_get(doc, "steps", int, ""), "steps")
    for i, arm in enumerate(arms):
        budget, where = (steps, "steps") if arm.steps is None else (arm.steps, f"arms[{i}].steps")
        if not arm.cpu_budget and budget // arm.k < 1:
            raise SpecError(where, f"{budget} env steps leave nothing for each of arms[{i}]'s {arm.k} members")
        if arm.cpu_seconds_of is not None:
            earlier = {a.name: a for a in arms[:i]}
            reference = earlier.get(arm.cpu_seconds_of)
            if reference is None or reference.cpu_budget:
                raise SpecError(
                    f"arms[{i}].cpu_seconds_of",
                    f"expected the name of an earlier arm with a step budget (its trial at each seed measures the "
                    f"CPU seconds); got {arm.cpu_seconds_of!r}, earlier arms: {', '.join(earlier) or 'none'}",
                )
    norm = _get(doc, "norm", str, "", "linf")
    if norm not in NORMS:
        raise SpecError("norm", f"expected one of {', '.join(NORMS)}; got {norm!r}")
    sac = _sac(_section(doc, "sac") or {})
    evaluation = _evaluation(_section(doc, "evaluation") or {})
    few = _section(doc, "few_shot")
    return ExperimentSpec(
        family=family,
        arms=arms,
        seeds=seeds,
        steps=steps,
        norm=norm,
        sac=sac,
        evaluation=evaluation,
        few_shot=None if few is None else _few_shot(few, fam),
        save_every=_positive(_get(doc, "save_every", int, "", 0), "save_every", 0),
        cpus_per_trial=_positive(_get(doc, "cpus_per_trial", int, "", 1), "cpus_per_trial"),
        max_retries=_positive(_get(doc, "max_retries", int, "", 3), "max_retries", 0),
    )


def _sac(doc: dict) -> dict[str, Any]:
    """The sac section: the SACConfig fields an experiment may set (rl/sac_config.py), each typed by its
    annotation and checked by the field's own check; the rest at their defaults."""
    known = {f.name for f in experiment_fields()}
    unknown = sorted(set(doc) - known)
    if unknown:
        raise SpecError(f"sac.{unknown[0]}", f"unknown field (known: {', '.join(sorted(known))})")
    hints = get_type_hints(SACConfig)
    values = {
        name: _typed(doc.get(name, default), hints[name], f"sac.{name}") for name, default in default_sac().items()
    }
    try:
        SACConfig(**values)
    except ConfigError as err:
        raise SpecError(f"sac.{err.field}", err.reason) from None
    return values


def _typed(value: Any, kind: Any, where: str) -> Any:
    """``value`` as the annotation ``kind`` of a SACConfig field (a list for a tuple), or SpecError naming it."""
    if kind == tuple[int, ...]:
        if isinstance(value, (list, tuple)) and value and all(isinstance(v, int) and not isinstance(v, bool)
                                                              for v in value):  # fmt: skip
            return tuple(value)
        raise SpecError(where, f"expected a non-empty list of integers; got {value!r}")
    accepted = {bool: (bool,), int: (int,), float: (int, float), str: (str,)}[kind]
    fits = isinstance(value, accepted) and (kind is bool or not isinstance(value, bool))  # True is no number here
    if not fits:
        raise SpecError(where, f"expected {_kind_name(kind)}; got {value!r}")
    return float(value) if kind is float else value


def _evaluation(doc: dict) -> EvalSpec:
    _no_unknown(doc, EvalSpec, "evaluation.")
    splits = tuple(_get(doc, "splits", list, "evaluation.", list(EvalSpec.splits)))
    if not splits or any(s not in TASK_SPLITS for s in splits):
        raise SpecError("evaluation.splits", f"expected a non-empty list of train and/or test; got {list(splits)}")
    max_tasks = _get(doc, "max_tasks", (int, type(None)), "evaluation.", None)
    return EvalSpec(
        episodes=_positive(_get(doc, "episodes", int, "evaluation.", EvalSpec.episodes), "evaluation.episodes"),
        splits=splits,
        max_tasks=None if max_tasks is None else _positive(max_tasks, "evaluation.max_tasks"),
    )


def _few_shot(doc: dict, family: Any) -> FewShotSpec:
    where = "few_shot."
    _no_unknown(doc, FewShotSpec, where)
    task_ids = tuple(_get(doc, "task_ids", list, where, []))
    for i, task_id in enumerate(task_ids):
        try:
            family.get_task(task_id)
        except (KeyError, ValueError) as err:
            raise SpecError(f"{where}task_ids[{i}]", str(err)) from None
    steps = _int_list(doc, "finetune_steps", where, list(FewShotSpec.finetune_steps))
    if min(steps) < 1:
        raise SpecError(f"{where}finetune_steps", f"expected budgets >= 1; got {list(steps)}")
    spec = FewShotSpec(
        tasks=_positive(_get(doc, "tasks", int, where, FewShotSpec.tasks), f"{where}tasks", 0),
        task_ids=task_ids,
        shots=_positive(_get(doc, "shots", int, where, FewShotSpec.shots), f"{where}shots"),
        finetune_steps=tuple(sorted(set(steps))),
        episodes=_positive(_get(doc, "episodes", int, where, FewShotSpec.episodes), f"{where}episodes"),
        learning_starts=_positive(
            _get(doc, "learning_starts", int, where, FewShotSpec.learning_starts), f"{where}learning_starts"
        ),
        scratch=_get(doc, "scratch", bool, where, True),
    )
    if not spec.tasks and not spec.task_ids:
        raise SpecError(f"{where}tasks", "no few-shot task: set tasks > 0 or list task_ids")
    return spec


def load_spec(path: str | Path) -> ExperimentSpec:
    """Read and validate a spec file (SpecError for an unreadable file too, naming it)."""
    try:
        doc = yaml.safe_load(Path(path).read_text())
    except OSError as err:
        raise SpecError("<file>", f"cannot read {path}: {err.strerror}") from None
    except yaml.YAMLError as err:
        raise SpecError("<file>", f"{path} is not valid YAML: {err}") from None
    return parse_spec(doc)


def spec_from_doc(doc: dict[str, Any]) -> ExperimentSpec:
    """Inverse of ExperimentSpec.to_doc (what a Ray worker rebuilds its spec from)."""
    few = doc["few_shot"]
    return ExperimentSpec(
        family=doc["family"],
        arms=tuple(ArmSpec(**a) for a in doc["arms"]),
        seeds=tuple(doc["seeds"]),
        steps=doc["steps"],
        norm=doc["norm"],
        sac=_sac(doc["sac"]),
        evaluation=EvalSpec(**(doc["evaluation"] | {"splits": tuple(doc["evaluation"]["splits"])})),
        few_shot=None
        if few is None
        else FewShotSpec(**(few | {k: tuple(few[k]) for k in ("task_ids", "finetune_steps")})),
        save_every=doc["save_every"],
        cpus_per_trial=doc["cpus_per_trial"],
        max_retries=doc["max_retries"],
    )
