"""The one registry of task families, so that ``--family NAME`` means the same thing in every tool and node."""

from __future__ import annotations

import importlib
from functools import cache

from pacman_ros.tasks.family import DescriptorError, TaskFamily, quoted

# name -> "module:class"; modules load on first use, so asking for one family never imports another's data.
_FAMILIES: dict[str, str] = {
    "halfcheetah_vel": "pacman_ros.tasks.halfcheetah_vel:HalfCheetahVelFamily",
    "halfcheetah_fwdback": "pacman_ros.tasks.halfcheetah_vel:HalfCheetahFwdBackFamily",
    "humanoid_dir": "pacman_ros.tasks.humanoid_dir:HumanoidDirFamily",
    "metaworld_mt50": "pacman_ros.tasks.metaworld_mt50:MetaWorldMT50Family",
    "metaworld_mt50_phi3": "pacman_ros.tasks.metaworld_mt50:MetaWorldMT50Phi3Family",
}


def family_names() -> list[str]:
    """Every registered family name, sorted."""
    return sorted(_FAMILIES)


@cache
def get_family(name: str) -> TaskFamily:
    """The family registered under ``name`` with its default (seeded) configuration; one shared instance per name."""
    if name not in _FAMILIES:
        raise DescriptorError(f"unknown task family {quoted(name)}; expected one of: {', '.join(family_names())}")
    module_name, class_name = _FAMILIES[name].split(":")
    family_cls = getattr(importlib.import_module(module_name), class_name)
    return family_cls()
