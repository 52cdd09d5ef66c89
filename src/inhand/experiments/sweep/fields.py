"""A frozen dataclass config's fields by dotted name: their types, values parsed from text, and
copies with one field replaced.

``controller.speed.ramp_s`` names the field ``ramp_s`` of the ``speed`` group of the
``controller`` group. A value's text is parsed to the field's annotated type: ``float``,
``int``, ``bool`` (true / false), ``str``, a ``Literal`` or an ``Enum`` (by value), a tuple of
numbers written ``X:Y:Z`` (the comma separates a sweep's values), ``T | None`` (``none``).
"""

from __future__ import annotations

import dataclasses
import enum
import math
import types
import typing
from functools import cache
from typing import Any, Literal, TypeVar, get_args, get_origin

from inhand.errors import ConfigError

__all__ = ["field_hint", "leaf_fields", "parse_value", "replace_path"]

C = TypeVar("C")

_TRUE = ("true", "yes", "1")
_FALSE = ("false", "no", "0")


@cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _is_group(hint: Any) -> bool:
    return isinstance(hint, type) and dataclasses.is_dataclass(hint)


def field_hint(root: type, path: str) -> Any:
    """The annotated type of the field ``path`` (dotted) of the dataclass ``root``.

    Raises:
        ConfigError: a part names no field (the message lists the fields that exist), or
            ``path`` names a group of settings rather than one setting.
    """
    cls, hint = root, None
    for i, part in enumerate(path.split(".")):
        if hint is not None and not _is_group(hint):
            done = ".".join(path.split(".")[:i])
            raise ConfigError(f"{done!r} is one setting, not a group: {path!r} does not exist")
        hints = _hints(cls)
        if part not in hints:
            raise ConfigError(
                f"{cls.__name__} has no field {part!r} (in {path!r}); its fields: "
                + ", ".join(hints)
            )
        hint = hints[part]
        cls = hint if _is_group(hint) else cls
    if _is_group(hint):
        inner = ", ".join(f"{path}.{n}" for n in _hints(hint))
        raise ConfigError(f"{path!r} is a group of settings; name one of them: {inner}")
    return hint


def leaf_fields(root: type, prefix: str = "") -> list[str]:
    """Every single setting of ``root`` by dotted name, groups expanded, in field order."""
    out: list[str] = []
    for name, hint in _hints(root).items():
        if _is_group(hint):
            out += leaf_fields(hint, f"{prefix}{name}.")
        else:
            out.append(prefix + name)
    return out


def _optional(hint: Any) -> Any | None:
    """T for ``T | None``, else None."""
    if get_origin(hint) in (typing.Union, types.UnionType):
        args = [a for a in get_args(hint) if a is not type(None)]
        if len(args) == 1 and len(get_args(hint)) == 2:
            return args[0]
    return None


def _number(text: str, kind: type, name: str) -> float | int:
    try:
        value = kind(text)
    except ValueError:
        what = "an integer" if kind is int else "a number"
        raise ConfigError(f"{name}: {text!r} is not {what}") from None
    if not math.isfinite(value):
        raise ConfigError(f"{name}: {text!r} is not a finite number")
    return value


def _choice(text: str, choices: list[Any], name: str) -> Any:
    for c in choices:
        if str(c.value if isinstance(c, enum.Enum) else c).lower() == text.lower():
            return c
    shown = ", ".join(str(c.value if isinstance(c, enum.Enum) else c) for c in choices)
    raise ConfigError(f"{name}: {text!r} is not one of {shown}")


def _tuple(text: str, hint: Any, name: str) -> tuple[float, ...]:
    args = get_args(hint)
    parts = text.split(":")
    n = None if len(args) == 2 and args[1] is Ellipsis else len(args)
    if n is not None and len(parts) != n:
        raise ConfigError(f"{name}: {text!r} is not {n} numbers written " + ":".join("X" * n))
    return tuple(float(_number(p, float, name)) for p in parts)


def parse_value(text: str, hint: Any, name: str) -> Any:
    """``text`` as a value of the annotated type ``hint``; ConfigError naming ``name`` and the
    text otherwise (see the module docstring for the forms)."""
    text = text.strip()
    inner = _optional(hint)
    if inner is not None:
        return None if text.lower() == "none" else parse_value(text, inner, name)
    if hint is bool:
        return _choice(text, [*_TRUE, *_FALSE], name) in _TRUE
    if hint in (int, float):
        return _number(text, hint, name)
    if hint is str:
        if not text:
            raise ConfigError(f"{name}: an empty value")
        return text
    if get_origin(hint) is Literal:
        return _choice(text, list(get_args(hint)), name)
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        return _choice(text, list(hint), name)
    if get_origin(hint) is tuple:
        return _tuple(text, hint, name)
    raise ConfigError(f"{name}: a setting of type {hint} cannot be swept")


def replace_path(config: C, path: str, value: Any) -> C:
    """A copy of ``config`` with the field ``path`` (dotted) set to ``value``; each group on the
    way is rebuilt, so its ``__post_init__`` checks the new value."""
    head, _, rest = path.partition(".")
    if not rest:
        return dataclasses.replace(config, **{head: value})  # type: ignore[type-var]
    inner = replace_path(getattr(config, head), rest, value)
    return dataclasses.replace(config, **{head: inner})  # type: ignore[type-var]
