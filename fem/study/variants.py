"""The variants of a study: parameter grids from ``--vary name=v1,v2,...`` and explicit lists."""

from __future__ import annotations

import ast
import itertools
import json
from dataclasses import dataclass
from pathlib import Path

from fem.script import ScriptError, parse_value


@dataclass(frozen=True)
class Variant:
    """One analysis of a study: its `name` (unique in the study; a group name in the study
    file) and the parameter overrides it applies to the script's defaults."""

    name: str
    parameters: dict

    def label(self) -> str:
        return ", ".join(f"{k}={v!r}" for k, v in self.parameters.items()) or "(defaults)"


def parse_values(text: str) -> list:
    """``"1.0,1.5,2"`` -> [1.0, 1.5, 2]: a comma-separated list of Python literals (lists and
    quoted strings may hold commas) or bare words (``4,circle`` -> [4, 'circle'])."""
    try:
        values = ast.literal_eval(f"[{text}]")
    except (ValueError, SyntaxError, TypeError, MemoryError, RecursionError):
        values = [parse_value(part.strip()) for part in text.split(",")]
    if not values:
        raise ScriptError(f"no values in {text!r}")
    return values


def parse_vary(items) -> dict[str, list]:
    """``["name=v1,v2", ...]`` -> {name: [values]}; a name given twice is an error."""
    out = {}
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name.isidentifier():
            raise ScriptError(f"--vary expects name=v1,v2,... with a parameter name, got "
                              f"{item!r}")
        if name in out:
            raise ScriptError(f"--vary {name}: given twice; list all its values in one --vary")
        try:
            out[name] = parse_values(text.strip())
        except ScriptError as exc:
            raise ScriptError(f"--vary {name}: {exc}") from None
    return out


def grid(vary: dict[str, list]) -> list[Variant]:
    """Every combination of the values in `vary` (the last name varies fastest), named by
    their index ``0``, ``1``, ...; no names at all give the one variant of the defaults."""
    names = list(vary)
    return [Variant(str(i), dict(zip(names, combo, strict=True)))
            for i, combo in enumerate(itertools.product(*vary.values()))]


def read_variants(path) -> list[Variant]:
    """An explicit list: a JSON file holding a list of objects ``{name: value}`` (one per
    variant, named by its index) or an object ``{variant name: {name: value}}``."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ScriptError(f"variants file {path}: cannot read it ({exc})") from None
    items = (list(data.items()) if isinstance(data, dict)
             else list(enumerate(data)) if isinstance(data, list) else None)
    if not items or not all(isinstance(p, dict) for _, p in items):
        raise ScriptError(f"variants file {path}: expected a non-empty JSON list of objects "
                          "{parameter: value}, or an object {variant name: {parameter: value}}")
    return [Variant(str(name), dict(p)) for name, p in items]
