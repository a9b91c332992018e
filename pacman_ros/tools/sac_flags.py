"""pacman-train's and pacman-eval's SAC flags, generated from the fields of SACConfig (rl/sac_config.py).

Each flag is a field's name with dashes (--batch-size), typed by the field's annotation, defaulting to the
field's default and documented by its help; a value the field's check refuses exits 2 naming the flag. No
torch is imported: `--help` and a refused setting cost nothing.
"""

from __future__ import annotations

import argparse
import os
from dataclasses import MISSING, fields
from typing import Any, get_type_hints

from pacman_ros.rl.sac_config import ConfigError, SACConfig


def _widths(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(w) for w in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated layer widths like 256,256; got {text!r}") from None


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def add_sac_flags(
    parser: argparse.ArgumentParser, names: tuple[str, ...], defaults: dict[str, Any] | None = None
) -> None:
    """A flag per SACConfig field in ``names``; ``defaults`` overrides a field's default for this command only."""
    hints = get_type_hints(SACConfig)
    by_name = {f.name: f for f in fields(SACConfig)}
    group = parser.add_argument_group("SAC settings (rl/sac_config.py)")
    for name in names:
        f, kind = by_name[name], hints[name]
        default = (defaults or {}).get(name, f.default if f.default is not MISSING else None)
        text = f"{f.metadata['help']} (default {_shown(default)})"
        if kind is bool:
            group.add_argument(_flag(name), action=argparse.BooleanOptionalAction, default=default, help=text)
        elif kind == tuple[int, ...]:
            group.add_argument(_flag(name), type=_widths, default=default, metavar="W,W", help=text)
        else:
            choices = f.metadata["choices"] or None
            group.add_argument(_flag(name), type=kind, default=default, choices=choices, help=text)


def _shown(value: Any) -> str:
    return ",".join(map(str, value)) if isinstance(value, tuple) else str(value)


def sac_config(
    parser: argparse.ArgumentParser, args: argparse.Namespace, names: tuple[str, ...], **fixed: Any
) -> SACConfig:
    """The SACConfig of the parsed flags (and ``fixed`` fields); a refused value exits 2 naming its flag."""
    try:
        return SACConfig(**{n: getattr(args, n) for n in names}, **fixed)
    except ConfigError as err:
        parser.error(f"{_flag(err.field)}: {err.reason}")


def default_threads() -> int:
    """The commands' --threads default: min(2, cores), fastest on an idle 2-core machine (1 when other work
    shares the cores)."""
    return min(2, os.cpu_count() or 1)
