"""Reading committee.yaml field by field: typed readers whose refusals name the file and the field.

Two rules keep a hostile file cheap to refuse: YAML anchors and aliases are refused (the writer never
emits them, and an alias is how a few hundred bytes expand to gigabytes), and every value a refusal
quotes is cut to a short summary of its type, size and first items.
"""

from __future__ import annotations

import reprlib
from typing import Any

import numpy as np
import yaml

SHORT = reprlib.Repr()  # quotes bad values in refusals: a few items, two levels deep, long strings cut
SHORT.maxlevel, SHORT.maxlist, SHORT.maxdict = 2, 6, 6
SHORT.maxstring, SHORT.maxlong, SHORT.maxother = 80, 40, 80


class ManifestError(ValueError):
    """A committee directory that cannot be used; the message names the file, the field and what was expected."""


def check_mapping(x: object, allowed: set[str], where: str, field: str) -> str:
    """Check that a list entry is a mapping with known keys only; returns ``field`` for later messages."""
    if not isinstance(x, dict):
        raise ManifestError(f"{where}: field '{field}': expected a mapping; got {type(x).__name__}")
    no_unknown_keys(x, allowed, where, field)
    return field


def no_unknown_keys(d: dict, allowed: set[str], where: str, field: str) -> None:
    unknown = sorted(str(x)[: SHORT.maxstring] for x in set(d) - allowed)
    if unknown:
        raise ManifestError(
            f"{where}: {field}: unknown field(s) {SHORT.repr(unknown)}; expected only {sorted(allowed)}"
        )


def field_name(field: str | None, key: str) -> str:
    """Dotted name of a field for error messages, e.g. members[2].checkpoint."""
    return f"{field}.{key}" if field else key


def get_field(d: dict, key: str, where: str, field: str | None, optional: bool = False) -> Any:
    if key not in d or d[key] is None:
        if optional:
            return None
        raise ManifestError(f"{where}: field '{field_name(field, key)}': missing")
    return d[key]


def int_field(d: dict, key: str, where: str, field: str | None = None) -> int:
    v = get_field(d, key, where, field)
    if isinstance(v, bool) or not isinstance(v, int):
        raise ManifestError(f"{where}: field '{field_name(field, key)}': expected an integer; got {quote(v)}")
    return v


def float_field(d: dict, key: str, where: str, field: str | None = None) -> float:
    v = get_field(d, key, where, field)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ManifestError(f"{where}: field '{field_name(field, key)}': expected a number; got {quote(v)}")
    try:
        return float(v)
    except OverflowError:  # YAML reads 1 followed by 400 zeros as an int that no float can hold
        raise ManifestError(
            f"{where}: field '{field_name(field, key)}': expected a number within float64 range; got {quote(v)}"
        ) from None


def str_field(d: dict, key: str, where: str, field: str | None = None, optional: bool = False) -> Any:
    v = get_field(d, key, where, field, optional)
    if v is not None and not isinstance(v, str):
        raise ManifestError(f"{where}: field '{field_name(field, key)}': expected a string; got {quote(v)}")
    return v


def str_list_field(d: dict, key: str, where: str, field: str | None = None) -> list[str]:
    v = d.get(key, [])
    if v is None:
        v = []
    if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
        raise ManifestError(f"{where}: field '{field_name(field, key)}': expected a list of task ids; got {quote(v)}")
    return list(v)


def list_field(d: dict, key: str, where: str) -> list:
    v = get_field(d, key, where, None)
    if not isinstance(v, list):
        raise ManifestError(f"{where}: field '{key}': expected a list; got {type(v).__name__}")
    return v


def vector_field(d: dict, key: str, where: str, field: str, dim: int) -> np.ndarray:
    v = get_field(d, key, where, field)
    ok = (
        isinstance(v, list)
        and len(v) == dim
        and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v)
    )
    try:
        arr = np.asarray(v, dtype=np.float64) if ok else None
    except OverflowError:  # an integer beyond float64 range
        arr = None
    if arr is None or not np.all(np.isfinite(arr)):
        raise ManifestError(
            f"{where}: field '{field}.{key}': expected a list of {dim} finite numbers (param_dim); got {quote(v)}"
        )
    return arr


def quote(v: object) -> str:
    """A bad value as a refusal shows it: type, size and the first few items, never longer than a line.

    repr() grows with its input: a list of a million ids, an integer of 400 digits.
    """
    if isinstance(v, np.ndarray):
        return f"an array of shape {v.shape}, dtype {v.dtype}"
    size = f" of {len(v)} item(s)" if isinstance(v, (list, dict)) else ""
    return f"{type(v).__name__}{size} {SHORT.repr(v)}"


class AliasFreeLoader(yaml.SafeLoader):
    """A SafeLoader that never follows an alias: the first anchor or alias is recorded, with where it is,
    and each alias is read as null, so nothing can expand while the rest of the file is checked.

    manifest.load_manifest refuses a file that had one (after the top-level field check, which names unknown
    fields first). Recording instead of raising at once lets the refusal name the field it sits in.
    """

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self.alias_found: tuple[str, str] | None = None  # (dotted field, "alias *a at line 3, column 9")
        self._path: list[str] = []

    def compose_node(self, parent: yaml.Node | None, index: object) -> yaml.Node:
        if parent is not None:
            key = index.value if isinstance(index, yaml.ScalarNode) else "<key>"
            self._path.append(f"[{index}]" if isinstance(index, int) else f".{key[: SHORT.maxstring]}")
        try:
            event = self.peek_event()
            if isinstance(event, yaml.AliasEvent) or event.anchor is not None:
                if self.alias_found is None:
                    what = "alias *" if isinstance(event, yaml.AliasEvent) else "anchor &"
                    mark = event.start_mark
                    self.alias_found = (
                        "".join(self._path).lstrip(".") or "<document>",
                        f"{what}{event.anchor[: SHORT.maxstring]} at line {mark.line + 1}, column {mark.column + 1}",
                    )
                if isinstance(event, yaml.AliasEvent):
                    self.get_event()
                    return yaml.ScalarNode("tag:yaml.org,2002:null", "", event.start_mark, event.end_mark)
            return super().compose_node(parent, index)
        finally:
            if parent is not None:
                self._path.pop()


class AliasFreeDumper(yaml.SafeDumper):
    """SafeDumper that writes a shared object twice rather than as an anchor and alias (which the loader refuses)."""

    def ignore_aliases(self, data: object) -> bool:
        return True
