"""Typed configuration from TOML: nested dataclasses, clear errors, ``--set`` overrides.

One generic loader, :func:`from_dict`, and its inverse, :func:`to_dict`: a TOML table is a
dataclass, its keys are the field names, nested tables are nested dataclasses. A field made
with :func:`typed_field` holds one of several classes; its table names the class in
``type`` (``[source] type = "lap"``), and :func:`to_dict` writes that name back, so
``from_dict(cls, to_dict(obj)) == obj``.
"""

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


TYPE_KEY = "type"
"""The key of a typed table that names its class."""


def typed_field(types: dict[str, type], **kwargs: Any) -> Any:
    """A dataclass field that holds an instance of one of ``types`` (name -> class), read from a
    table whose ``type`` key names the class; without ``type``, the class of the default."""
    return dataclasses.field(metadata={"types": types}, **kwargs)


def type_name(types: dict[str, type], obj: Any) -> str:
    """The name of ``obj``'s class in ``types`` (its class name when it is not registered)."""
    return next((name for name, cls in types.items() if type(obj) is cls), type(obj).__name__)


def _typed(f: dataclasses.Field, value: Any, where: str) -> Any:
    types = f.metadata["types"]
    if not isinstance(value, dict):
        raise InputError(f"{where}: expected a table, got {value!r}")
    table = dict(value)
    kind = table.pop(TYPE_KEY, None)
    if kind is None and f.default_factory is not dataclasses.MISSING:
        kind = type_name(types, f.default_factory())
    if kind not in types:
        raise InputError(f"{where}.{TYPE_KEY} must be one of {', '.join(types)}, got {kind!r}")
    return from_dict(types[kind], table, where)


def _convert(hint: Any, value: Any, where: str) -> Any:
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        errors = []
        for option in (a for a in args if a is not type(None)):
            try:
                return _convert(option, value, where)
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
        return from_dict(hint, value, where)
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


def from_dict(cls: type, data: dict[str, Any], where: str = "") -> Any:
    """Build the dataclass ``cls`` from a dict (nested tables -> nested dataclasses).

    Unknown keys are an error that suggests the closest field names; values are checked
    against the type hints; the dataclass's own ``__post_init__`` checks apply.

    Parameters
    ----------
    cls : type
        A dataclass type.
    data : dict
        Its fields.
    where : str
        Location for messages (e.g. ``algorithm.mpc``).

    Returns
    -------
    object
        The instance.
    """
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init and not f.name.startswith("_")}
    names = list(fields)
    kwargs = {}
    for key, value in data.items():
        path = f"{where}.{key}" if where else key
        if key not in fields:
            close = difflib.get_close_matches(key, names, n=2)
            fix = f"did you mean {' or '.join(close)}?" if close else f"known keys: {', '.join(names)}"
            raise InputError(f"unknown key '{path}'", fix=fix)
        typed = "types" in fields[key].metadata
        kwargs[key] = _typed(fields[key], value, path) if typed else _convert(hints[key], value, path)
    for name, f in fields.items():
        if name not in kwargs and f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            types = f.metadata.get("types")
            fix = f"add [{name}] with {TYPE_KEY} = one of {', '.join(types)}" if types else None
            problem = f"{where or cls.__name__} has no [{name}] table" if types else f"{where}: missing '{name}'"
            raise InputError(problem, fix=fix)
    try:
        return cls(**kwargs)
    except InputError:
        raise
    except (TypeError, ValueError) as exc:
        raise InputError(f"{where or cls.__name__}: {exc}") from None


def to_dict(obj: Any) -> Any:
    """A dataclass (nested) as plain dicts and lists in the TOML layout (the inverse of
    :func:`from_dict`; ``None`` stays ``None``), for dumps, overrides and metrics.json."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out = {}
        for f in dataclasses.fields(obj):
            if f.name.startswith("_"):
                continue
            value = getattr(obj, f.name)
            types = f.metadata.get("types")
            out[f.name] = {TYPE_KEY: type_name(types, value), **to_dict(value)} if types else to_dict(value)
        return out
    if isinstance(obj, (list, tuple)):
        return [to_dict(v) for v in obj]
    return obj
