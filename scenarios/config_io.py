"""Typed configuration from TOML: nested dataclasses, clear errors, ``--set`` overrides."""

from __future__ import annotations

import dataclasses
import difflib
import tomllib
import types
import typing
from pathlib import Path
from typing import Any

from scenarios.errors import InputError


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file, with an :class:`InputError` naming the file on failure."""
    try:
        return tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"cannot read the file ({exc.strerror})", source=str(path)) from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"not valid TOML: {exc}", source=str(path)) from None


def parse_value(text: str) -> Any:
    """A ``--set`` value: TOML syntax (numbers, booleans, arrays, quoted strings), else a string."""
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        return text


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Apply ``key.sub=value`` overrides to a nested dict (returns a new dict).

    Parameters
    ----------
    data : dict
        The parsed TOML.
    overrides : list of str
        ``dotted.key=value`` items.

    Returns
    -------
    dict
        A deep copy with the overrides set.
    """
    import copy

    out = copy.deepcopy(data)
    for item in overrides:
        if "=" not in item:
            raise InputError(f"--set needs key=value, got '{item}'", fix="for example --set algorithm.mpc.preview=true")
        key, text = item.split("=", 1)
        parts = key.strip().split(".")
        node = out
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise InputError(f"--set {key}: '{part}' is a value, not a table")
        node[parts[-1]] = parse_value(text.strip())
    return out


def _convert(hint: Any, value: Any, where: str, base: Any = None) -> Any:
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        errors = []
        for option in (a for a in args if a is not type(None)):
            try:
                nested = base if dataclasses.is_dataclass(option) and isinstance(base, option) else None
                return _convert(option, value, where, nested)
            except (InputError, TypeError, ValueError) as exc:
                errors.append(str(exc))
        raise InputError(f"{where}: {value!r} fits none of the allowed types", fix="; ".join(errors))
    if origin is typing.Literal:
        if value not in args:
            raise InputError(f"{where}: {value!r} is not one of {list(args)}")
        return value
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise InputError(f"{where}: expected an array, got {value!r}")
        item = args[0] if args else Any
        return tuple(_convert(item, v, f"{where}[{i}]") for i, v in enumerate(value))
    if dataclasses.is_dataclass(hint):
        if not isinstance(value, dict):
            raise InputError(f"{where}: expected a table, got {value!r}")
        return from_dict(hint, value, where, base)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"{where}: expected a number, got {value!r}")
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"{where}: expected an integer, got {value!r}")
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise InputError(f"{where}: expected true or false, got {value!r}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise InputError(f"{where}: expected a string, got {value!r}")
        return value
    return value


def from_dict(cls: type, data: dict[str, Any], where: str = "", base: Any = None) -> Any:
    """Build the dataclass ``cls`` from a dict (nested tables -> nested dataclasses).

    Unknown keys are an error that suggests the closest field names; values are checked
    against the type hints; the dataclass's own ``__post_init__`` checks apply. A nested
    table that gives only some fields keeps the others from the default it replaces (the
    parent's default instance, e.g. a tuned channel), not from the nested class's defaults.

    Parameters
    ----------
    cls : type
        A dataclass type.
    data : dict
        Its fields.
    where : str
        Location for messages (e.g. ``algorithm.mpc``).
    base : object, optional
        An instance of ``cls`` whose values stand for the fields ``data`` does not give.

    Returns
    -------
    object
        The instance.
    """
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init and not f.name.startswith("_")}
    names = list(fields)
    kwargs = {name: getattr(base, name) for name in names} if base is not None else {}
    for key, value in data.items():
        path = f"{where}.{key}" if where else key
        if key not in names:
            close = difflib.get_close_matches(key, names, n=2)
            fix = f"did you mean {' or '.join(close)}?" if close else f"known keys: {', '.join(names)}"
            raise InputError(f"unknown key '{path}'", fix=fix)
        default = getattr(base, key) if base is not None else _nested_default(fields[key])
        kwargs[key] = _convert(hints[key], value, path, default if dataclasses.is_dataclass(default) else None)
    try:
        return cls(**kwargs)
    except InputError:
        raise
    except (TypeError, ValueError) as exc:
        raise InputError(f"{where or cls.__name__}: {exc}") from None


def _nested_default(f: dataclasses.Field) -> Any:
    """The default of a field when it is a dataclass instance made by its factory, else None."""
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return f.default if dataclasses.is_dataclass(f.default) else None


def to_dict(obj: Any) -> Any:
    """A dataclass (nested) as plain dicts and lists, for TOML-like dumps and metrics.json."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_dict(getattr(obj, f.name)) for f in dataclasses.fields(obj) if not f.name.startswith("_")}
    if isinstance(obj, (list, tuple)):
        return [to_dict(v) for v in obj]
    return obj
