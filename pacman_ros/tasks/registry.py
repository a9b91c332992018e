"""The one registry of task families, so that ``--family NAME`` means the same thing in every tool and node.

Families are entry points of the group ``pacman_ros.task_families``, read through ``importlib.metadata``:
the built-in ones in this project's pyproject.toml, a plugin's in its own (docs/tasks.md). An entry point
names a ``TaskFamily`` subclass (built with no arguments) or a function of no arguments that returns a
family; it is loaded on first use, so asking for one family never imports another's data or code.

A family that cannot be used (its module fails to import, it gives something that is no ``TaskFamily``,
it breaks the contract, or two distributions claim its name) raises ``FamilyPluginError``, one line that
names the distribution and the entry point; every other family still loads. Two claims on one name are
refused for both, a built-in's included: which one a committee or a checkpoint meant cannot be guessed.
"""

from __future__ import annotations

import importlib.metadata
import re
from functools import cache

from pacman_ros.tasks.family import DescriptorError, Task, TaskFamily, quoted

GROUP = "pacman_ros.task_families"
BUILT_IN = "pacman-ros"  # the distribution whose entry points are the built-in families
MAX_REASON_CHARS = 300  # a plugin's own error message, cut: the refusal is one line in a log


class FamilyPluginError(DescriptorError):
    """A registered family that cannot be used; the message names its distribution and entry point."""


def family_names() -> list[str]:
    """Every registered family name, sorted (a broken plugin's too: asking for it says what is wrong)."""
    return sorted(_entry_points())


@cache
def get_family(name: str) -> TaskFamily:
    """The family registered under ``name`` with its default (seeded) configuration; one shared instance per name."""
    claims = _entry_points().get(name)
    if not claims:
        names = family_names()
        if not names:
            raise DescriptorError(
                f"unknown task family {quoted(name)}: no task families are registered (entry-point group {GROUP}); "
                "expected pacman-ros to be installed: pip install -e ."
            )
        raise DescriptorError(f"unknown task family {quoted(name)}; expected one of: {', '.join(names)}")
    if len(claims) > 1:
        built_in = any(_distribution_name(ep) == BUILT_IN for ep in claims)
        raise FamilyPluginError(
            f"task family {name!r} is registered {len(claims)} times: by {'; by '.join(_where(ep) for ep in claims)}. "
            + (
                "A plugin may not take a built-in family's name: rename the plugin's entry point or uninstall it"
                if built_in
                else "Expected one claim: rename one plugin's entry point or uninstall it"
            )
        )
    return _load(claims[0])


@cache
def _entry_points() -> dict[str, list[importlib.metadata.EntryPoint]]:
    """Name -> every entry point that claims it, built-ins first (read once per process)."""
    found: dict[str, list[importlib.metadata.EntryPoint]] = {}
    for ep in importlib.metadata.entry_points(group=GROUP):
        found.setdefault(ep.name, []).append(ep)
    for claims in found.values():
        claims.sort(key=lambda ep: _distribution_name(ep) != BUILT_IN)
    return found


def _load(ep: importlib.metadata.EntryPoint) -> TaskFamily:
    """The family an entry point gives, checked against the contract; FamilyPluginError naming it otherwise."""
    where = f"task family {ep.name!r} from {_where(ep)}"
    try:
        target = ep.load()
    except Exception as err:  # anything a plugin's import raises is that plugin's fault, not the caller's
        raise FamilyPluginError(f"{where} fails to import: {_one_line(err)}") from None
    if isinstance(target, type) and not issubclass(target, TaskFamily):
        raise FamilyPluginError(f"{where} names the class {target.__name__}: expected a TaskFamily subclass")
    if not callable(target):
        raise FamilyPluginError(
            f"{where} names a {type(target).__name__}: expected a TaskFamily subclass or a function returning one"
        )
    try:
        family = target()
    except Exception as err:
        raise FamilyPluginError(f"{where} cannot be built: {_one_line(err)}") from None
    if not isinstance(family, TaskFamily):
        raise FamilyPluginError(f"{where} returned a {type(family).__name__}: expected a TaskFamily")
    problem = _contract_problem(family, ep.name)
    if problem:
        raise FamilyPluginError(f"{where} breaks the TaskFamily contract (docs/tasks.md): {problem}")
    return family


def _contract_problem(family: TaskFamily, name: str) -> str:
    """What a built family lacks of what every tool and node reads from it ("" if nothing)."""
    if getattr(family, "name", None) != name:
        return f"its name is {getattr(family, 'name', None)!r}: expected the entry point's name {name!r}"
    for attr in ("param_dim", "obs_dim", "action_dim", "max_episode_steps"):
        value = getattr(family, attr, None)
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            return f"{attr} is {value!r}: expected a positive int"
    if not isinstance(getattr(family, "has_success", None), bool):
        return f"has_success is {getattr(family, 'has_success', None)!r}: expected a bool"
    env_class = getattr(family, "env_class", None)
    if not isinstance(env_class, str) or not re.fullmatch(r"[\w.]+:\w+", env_class):
        return f"env_class is {env_class!r}: expected 'module:Class' of its TaskEnv subclass"
    try:
        tasks = family.tasks("train"), family.tasks("test")
    except Exception as err:
        return f"tasks() raised {_one_line(err)}"
    if not tasks[0]:
        return "it has no training tasks"
    ids = []
    for task in tasks[0] + tasks[1]:
        if not isinstance(task, Task) or task.params.shape != (family.param_dim,):
            return f"its tasks must be Tasks with {family.param_dim} parameter(s); got {task!r}"
        ids.append(task.task_id)
    if len(set(ids)) != len(ids):
        return "its task ids repeat: expected each id once across the train and test splits"
    return ""


def _distribution_name(ep: importlib.metadata.EntryPoint) -> str:
    """The distribution's normalised name (PEP 503), "" if unknown."""
    dist = ep.dist
    return re.sub(r"[-_.]+", "-", dist.name).lower() if dist is not None and dist.name else ""


def _where(ep: importlib.metadata.EntryPoint) -> str:
    """The entry point as its pyproject.toml writes it, and the distribution that declares it."""
    dist = ep.dist
    owner = f"distribution '{dist.name} {dist.version}'" if dist is not None else "an unknown distribution"
    return f"entry point '{ep.name} = {ep.value}' (group {GROUP}) of {owner}"


def _one_line(err: BaseException) -> str:
    """An exception as one short line: its type and the first line of its message."""
    text = str(err).strip().splitlines()[0] if str(err).strip() else ""
    line = f"{type(err).__name__}: {text}" if text else type(err).__name__
    return line if len(line) <= MAX_REASON_CHARS else line[:MAX_REASON_CHARS] + "..."
