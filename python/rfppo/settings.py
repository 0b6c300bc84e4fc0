"""Configuration dataclasses made from the C++ setting tables (``rfppo/config_table.hpp``):
one schema per config (name, kind, unit, default, range, meaning), written once in C++; the
bindings read dicts through it and Python gets its dataclasses, defaults and docs from it."""

from __future__ import annotations

import dataclasses
from typing import Any

_TYPES = {"bool": bool, "int": int, "float": float, "list": tuple, "str": str}


def describe(setting: dict[str, Any]) -> str:
    """One line of documentation for a setting of a table."""
    unit = f" [{setting['unit']}]" if setting["unit"] else ""
    default = setting["default"]
    if setting["kind"] == "list":
        default = tuple(default)
    bounds = ""
    if setting["kind"] in ("int", "float", "list"):
        bounds = f", in [{setting['min']:g}, {setting['max']:g}]"
    elif setting.get("choices"):
        bounds = f", one of {', '.join(setting['choices'])}"
    return f"{setting['name']}{unit} = {default!r}{bounds}: {setting['doc']}"


def names(table: list[dict[str, Any]]) -> tuple[str, ...]:
    return tuple(s["name"] for s in table)


def make_dataclass(name: str, table: list[dict[str, Any]], summary: str, module: str, what: str) -> type:
    """A dataclass with one field per setting of `table` (its default; lists as tuples), a
    docstring listing every setting, and ``from_kwargs`` (unknown names refused) and
    ``to_native`` (the dict the C++ side reads)."""

    def from_kwargs(cls, **kwargs: Any):
        unknown = sorted(set(kwargs) - set(cls.SETTINGS))
        if unknown:
            raise ValueError(f"unknown {cls.WHAT} key(s): {', '.join(unknown)}")
        return cls(**kwargs)

    def to_native(self) -> dict[str, Any]:
        return {f.name: (list(v) if isinstance(v, (tuple, list)) else v)
                for f in dataclasses.fields(self) for v in (getattr(self, f.name),)}

    fields = [(s["name"], _TYPES[s["kind"]],
               dataclasses.field(default=tuple(s["default"]) if s["kind"] == "list" else s["default"], metadata=s))
              for s in table]
    cls = dataclasses.make_dataclass(name, fields, namespace={
        "from_kwargs": classmethod(from_kwargs), "to_native": to_native,
        "SETTINGS": {s["name"]: s for s in table}, "WHAT": what})
    cls.__module__ = module
    cls.__doc__ = summary + "\n\nSettings (SI units; the C++ table in rfppo/config_table.hpp is their source):\n\n" + \
        "\n".join(f"- {describe(s)}" for s in table)
    return cls
