"""Dataclass <-> JSON-able values, driven by type hints, with errors that name the field.

``decode(cls, data)`` raises ``DecodeError`` whose message is a path like
``rooms[2].bounds: expected 4 numbers, got 3``; callers prefix the file name.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from functools import lru_cache


class DecodeError(ValueError):
    """A value that does not fit its declared type; ``str()`` names the field path."""


def encode(value):
    """A dataclass (nested, tuples, optionals) as plain dicts, lists, numbers and strings."""
    if dataclasses.is_dataclass(value):
        return {f.name: encode(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, tuple):
        return [encode(v) for v in value]
    return value


@lru_cache(maxsize=None)
def _hints(cls) -> dict:
    return typing.get_type_hints(cls)


def decode(tp, data, path: str = "$"):
    """``data`` (as produced by ``encode``) back into type ``tp``."""
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        return _decode_dataclass(tp, data, path)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if data is None and type(None) in args:
            return None
        inner = [a for a in args if a is not type(None)]
        return decode(inner[0], data, path)
    if origin is tuple:
        return _decode_tuple(tp, data, path)
    if tp is float:
        if isinstance(data, bool) or not isinstance(data, (int, float)):
            raise DecodeError(f"{path}: expected a number, got {data!r}")
        return float(data)
    if tp in (int, str, bool):
        if not isinstance(data, tp) or (tp is int and isinstance(data, bool)):
            raise DecodeError(f"{path}: expected {tp.__name__}, got {data!r}")
        return data
    raise TypeError(f"unsupported type {tp!r} at {path}")


def _decode_dataclass(cls, data, path: str):
    if not isinstance(data, dict):
        raise DecodeError(f"{path}: expected an object, got {type(data).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise DecodeError(f"{path}.{unknown[0]}: unknown field")
    hints = _hints(cls)
    kwargs = {}
    for name, f in fields.items():
        if name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise DecodeError(f"{path}.{name}: missing")
            continue
        kwargs[name] = decode(hints[name], data[name], f"{path}.{name}")
    return cls(**kwargs)


def _decode_tuple(tp, data, path: str):
    if not isinstance(data, (list, tuple)):
        raise DecodeError(f"{path}: expected a list, got {type(data).__name__}")
    args = typing.get_args(tp)
    if len(args) == 2 and args[1] is Ellipsis:
        return tuple(decode(args[0], v, f"{path}[{i}]") for i, v in enumerate(data))
    if len(data) != len(args):
        raise DecodeError(f"{path}: expected {len(args)} values, got {len(data)}")
    return tuple(decode(a, v, f"{path}[{i}]") for i, (a, v) in enumerate(zip(args, data)))
