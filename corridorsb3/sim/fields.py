"""One validator for the package's typed configurations.

A dataclass field carries its bounds beside it (:func:`field`: a range, choices, a check of its own). :func:`parse`
builds a dataclass from a mapping (a YAML file, a model zip's JSON), :func:`merge` puts a partial mapping on an
instance and :func:`check` checks a partial mapping alone. All three coerce each value by the field's annotation
(YAML's ``1e6`` is an integer, an ``int`` is a ``float``, never a ``bool``), check its bounds and refuse unknown keys,
each refusal one line that names the key's path. A nested dataclass takes a mapping (or, where it has
``from_preset``, a preset's name). :func:`check_bounds` checks an instance built directly (its ``validate()``
calls it) in the same words, coercing nothing.

What a class calls its keys in those lines is its ``NOUN`` class attribute (``hyperparameter``), else
``<Class> option``; its ``RETIRED`` class attribute maps keys that are gone to the reason.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
import numbers
import types
import typing
from collections.abc import Mapping
from typing import Any, Callable

MISSING = dataclasses.MISSING


def field(default: Any = MISSING, *, default_factory: Any = MISSING, lo: float | None = None,
          hi: float | None = None, lo_open: bool = False, choices: tuple | Callable[[], tuple] | None = None,
          check: Callable[[Any, str], Any] | None = None, convert: Callable[[Any, str], Any] | None = None,
          dump: Callable[[Any], Any] | None = None) -> Any:
    """A dataclass field with its bounds.

    :param lo: the smallest value (``lo_open``: excluded); ``hi``: the largest.
    :param choices: the values it may take, or a function that returns them (read when checked).
    :param check: ``check(value, name)`` after the type's coercion: returns the value (coerced further) or raises a
        one-line ``ValueError`` that starts with ``name``.
    :param convert: ``convert(raw, name)`` instead of the type's coercion, for a type a mapping does not spell
        field by field (an observation layout); ``dump`` is its inverse for :func:`to_json`.
    """
    meta = {k: v for k, v in (("lo", lo), ("hi", hi), ("choices", choices), ("check", check),
                              ("convert", convert), ("dump", dump)) if v is not None}
    if lo_open:
        meta["lo_open"] = True
    return dataclasses.field(default=default, default_factory=default_factory, metadata=meta)


def noun(cls: type) -> str:
    """What ``cls`` calls one of its keys in a refusal."""
    return getattr(cls, "NOUN", f"{cls.__name__} option")


@functools.lru_cache(maxsize=None)
def hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def parse(cls: type, mapping: Any, where: str = "") -> Any:
    """An instance of dataclass ``cls`` from ``mapping``: every key known, coerced and in range, the missing ones at
    their defaults (a field without one must be given), then its ``validate()`` if it has one (what no single field
    decides). ``where`` prefixes the keys' paths (``warm_start.``).

    :raises ValueError: one line naming the key.
    """
    fields = _fields(cls, mapping, where)
    values: dict[str, Any] = {}
    for key, value in mapping.items():
        values[key] = _value(cls, fields[key], value, None, f"{where}{key}", partial=False)
    missing = [f"{where}{name}" for name, f in fields.items()
               if name not in values and f.default is MISSING and f.default_factory is MISSING]
    if missing:
        raise ValueError(f"missing {noun(cls)}(s) {', '.join(missing)}")
    obj = cls(**values)
    if hasattr(obj, "validate"):
        obj.validate()
    return obj


def merge(base: Any, overrides: Any, where: str = "") -> Any:
    """A copy of dataclass instance ``base`` with the partial mapping ``overrides`` on it: a nested dataclass is
    merged field by field, a free-form mapping key by key (:func:`deep_merge`), anything else replaced.

    :raises ValueError: one line naming the key.
    """
    if not overrides:
        return base
    fields = _fields(type(base), overrides, where)
    changes = {key: _value(type(base), fields[key], value, getattr(base, key), f"{where}{key}", partial=False)
               for key, value in overrides.items()}
    return dataclasses.replace(base, **changes)


def check(cls: type, mapping: Any, where: str = "") -> None:
    """The keys ``mapping`` gives are fields of ``cls``, of their types and in range (a nested mapping alike);
    nothing is required, nothing built (a partial configuration: a stage's keys).

    :raises ValueError: one line naming the key.
    """
    fields = _fields(cls, mapping, where)
    for key, value in mapping.items():
        _value(cls, fields[key], value, None, f"{where}{key}", partial=True)


def check_bounds(obj: Any, where: str = "") -> None:
    """Every field of dataclass instance ``obj`` (one built directly, ``EnvConfig(dt_s=0.0)``) is of its type and
    within its bounds, in the words :func:`parse` and :func:`merge` refuse a mapping's value with; a nested
    dataclass alike, its keys' paths prefixed (``observation.max_nodes``). Nothing is coerced: an integer is not a
    ``bool``, a float is not an ``int``, though an integer is a ``float``. A class's ``validate()`` calls it first,
    then checks what no single field decides. ``where`` prefixes the keys' paths.

    :raises ValueError: one line naming the key.
    """
    cls = type(obj)
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        path = f"{where}{f.name}"
        name = f"{noun(cls)} {path}"
        meta, hint = f.metadata, hints(cls)[f.name]
        if "convert" not in meta:
            try:
                _check_type(hint, value, name, path)
            except _TypeRefusal as exc:
                raise _number_refusal(meta, exc, name) from None
        if "check" in meta and value is not None:
            meta["check"](value, name)
        members = typing.get_args(hint) if typing.get_origin(hint) in (typing.Union, types.UnionType) else (hint,)
        # An int in a float field is a float, as parse and merge make it: its range is a number's.
        _bounds(meta, value, name, isinstance(value, int) and float not in members)


def _check_type(hint: Any, value: Any, name: str, path: str) -> None:
    """``value`` is already of type ``hint`` (:func:`check_bounds`); the refusals are :func:`_coerce`'s."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        members = typing.get_args(hint)
        if value is None and type(None) in members:
            return
        members = tuple(m for m in members if m is not type(None))
        if len(members) == 1:
            return _check_type(members[0], value, name, path)
        for m in members:
            try:
                return _check_type(m, value, name, path)
            except ValueError:
                pass
        raise ValueError(f"{name} takes {' or '.join(_kind(m) for m in members)}, got {value!r}")
    if hint is bool:
        if not isinstance(value, bool):
            raise ValueError(f"{name} must be true or false, got {value!r}")
    elif hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _TypeRefusal("an integer", value)
    elif hint is float:
        if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
            raise _TypeRefusal("a finite number", value)
    elif hint is str:
        if not isinstance(value, str):
            raise ValueError(f"{name} must be a string, got {value!r}")
    elif dataclasses.is_dataclass(hint):
        if not isinstance(value, hint):
            raise ValueError(f"{name} must be of type {hint.__name__}, got {value!r}")
        check_bounds(value, f"{path}.")


def to_json(obj: Any) -> Any:
    """A dataclass (nested ones included) as plain JSON values: mappings, lists, numbers, strings."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out = {}
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            dump = f.metadata.get("dump")
            out[f.name] = dump(value) if dump is not None and value is not None else to_json(value)
        return out
    if isinstance(obj, Mapping):
        return {k: to_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_json(v) for v in obj]
    return copy.deepcopy(obj)


#: Mappings that are one value, not options: one on top replaces the one under it whole (an aircraft mix's weights
#: are relative, and a setting's empty mix means one type).
WHOLE_KEYS = frozenset({"aircraft_mix"})


def deep_merge(base: Mapping, extra: Mapping) -> dict:
    """A copy of ``base`` with ``extra`` on top; nested mappings are merged (but those of :data:`WHOLE_KEYS`),
    anything else replaced."""
    out = copy.deepcopy(dict(base))
    for k, v in extra.items():
        merge = isinstance(v, Mapping) and isinstance(out.get(k), Mapping) and k not in WHOLE_KEYS
        out[k] = deep_merge(out[k], v) if merge else copy.deepcopy(v)
    return out


# --- the coercion of one value ----------------------------------------------------------------------------------
class _TypeRefusal(ValueError):
    """A value that is not the number its field takes; :func:`_value` words it with the field's bounds."""

    def __init__(self, kind: str, value: Any) -> None:
        super().__init__(f"must be {kind}, got {value!r}")
        self.kind, self.value = kind, value


def _fields(cls: type, mapping: Any, where: str) -> dict[str, dataclasses.Field]:
    if not isinstance(mapping, Mapping):
        what = where.rstrip(".") or cls.__name__
        raise ValueError(f"{what} must be a mapping of {noun(cls)}s, got {mapping!r}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    retired = getattr(cls, "RETIRED", {})
    unknown = [str(k) for k in mapping if k not in fields]
    for key in unknown:
        if key in retired:
            raise ValueError(f"{where}{key} is gone: {retired[key]}")
    if unknown:
        raise ValueError(f"unknown {noun(cls)} {', '.join(where + k for k in sorted(unknown))}; "
                         f"valid: {', '.join(sorted(fields))}")
    return fields


def _value(owner: type, f: dataclasses.Field, value: Any, current: Any, path: str, partial: bool) -> Any:
    name = f"{noun(owner)} {path}"
    meta = f.metadata
    if "convert" in meta:
        value = meta["convert"](value, name)
    else:
        try:
            value = _coerce(hints(owner)[f.name], value, current, name, path, partial)
        except _TypeRefusal as exc:
            raise _number_refusal(meta, exc, name) from None
    if "check" in meta and value is not None:
        value = meta["check"](value, name)
    _bounds(meta, value, name)
    return value


def _number_refusal(meta: Mapping[str, Any], exc: _TypeRefusal, name: str) -> ValueError:
    """A number of the wrong kind, worded with the numbers its field takes (its bounds) where it has them."""
    bounded = "lo" in meta or "hi" in meta
    kind = _span(meta.get("lo"), meta.get("hi"), meta.get("lo_open", False), exc.kind == "an integer") \
        if bounded else exc.kind
    return ValueError(f"{name} must be {kind}, got {exc.value!r}")


def _coerce(hint: Any, value: Any, current: Any, name: str, path: str, partial: bool) -> Any:
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        members = typing.get_args(hint)
        if value is None and type(None) in members:
            return None
        members = tuple(m for m in members if m is not type(None))
        if len(members) == 1:
            return _coerce(members[0], value, current, name, path, partial)
        for m in members:   # the first member the value is an instance of (an int is a float)
            if _is_instance(value, m):
                return _coerce(m, value, current, name, path, partial)
        raise ValueError(f"{name} takes {' or '.join(_kind(m) for m in members)}, got {value!r}")
    if hint is Any:
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ValueError(f"{name} must be true or false, got {value!r}")
        return value
    if hint is int:
        if isinstance(value, float) and value.is_integer():
            value = int(value)   # YAML's 1e6
        if isinstance(value, bool) or not isinstance(value, int):
            raise _TypeRefusal("an integer", value)
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise _TypeRefusal("a finite number", value)
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise ValueError(f"{name} must be a string, got {value!r}")
        return value
    if origin in (dict, Mapping) or hint in (dict, Mapping):
        if not isinstance(value, Mapping):
            raise ValueError(f"{name} must be a mapping, got {value!r}")
        return deep_merge(current, value) if isinstance(current, Mapping) else copy.deepcopy(dict(value))
    if origin in (list, tuple):
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"{name} must be a list, got {value!r}")
        (item,) = typing.get_args(hint)[:1] or (Any,)
        return [_coerce(item, v, None, name, path, partial) for v in value]
    if dataclasses.is_dataclass(hint):
        return _nested(hint, value, current, name, path, partial)
    raise TypeError(f"{name}: no coercion for {hint!r}")


def _nested(cls: type, value: Any, current: Any, name: str, path: str, partial: bool) -> Any:
    if isinstance(value, cls):
        return value
    if hasattr(cls, "from_preset"):
        if isinstance(value, str):
            return _preset(cls, value, name)
        if isinstance(value, Mapping) and "preset" in value:
            # A preset with some fields changed on top: {preset: authors-code, v_max_mps: 80}.
            rest = {k: v for k, v in value.items() if k != "preset"}
            base = _preset(cls, value["preset"], f"{name}.preset")
            if partial:
                check(cls, rest, f"{path}.")
                return None
            return merge(base, rest, f"{path}.")
    if not isinstance(value, Mapping):
        raise ValueError(f"{name} must be a mapping of {cls.__name__} fields, got {value!r}")
    if partial:
        check(cls, value, f"{path}.")
        return None
    if current is not None:
        return merge(current, value, f"{path}.")
    return parse(cls, value, f"{path}.")


def _preset(cls: type, value: Any, name: str) -> Any:
    try:
        return cls.from_preset(value)
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None


def _bounds(meta: Mapping[str, Any], value: Any, name: str, integer: bool | None = None) -> None:
    """``value`` is one of the field's choices and within its range; ``integer``: word the range as an integer's
    (by default: where ``value`` is an ``int``)."""
    choices = meta.get("choices")
    if choices is not None and value is not None:
        choices = choices() if callable(choices) else choices
        if value not in choices:
            raise ValueError(f"{name} must be one of {', '.join(map(str, choices))}, got {value!r}")
    lo, hi = meta.get("lo"), meta.get("hi")
    if (lo is None and hi is None) or isinstance(value, bool) or not isinstance(value, (int, float)):
        return
    lo_open = meta.get("lo_open", False)
    if (lo is not None and (value < lo or (lo_open and value == lo))) or (hi is not None and value > hi):
        integer = isinstance(value, int) if integer is None else integer
        raise ValueError(f"{name} must be {_span(lo, hi, lo_open, integer)}, got {value!r}")


def _span(lo: float | None, hi: float | None, lo_open: bool, integer: bool) -> str:
    if integer:
        if lo is not None and hi is not None:
            return f"an integer in {lo:,}..{hi:,}"
        return f"an integer >= {lo:,}" if lo is not None else f"an integer <= {hi:,}"
    if lo is not None and hi is not None:
        return f"a number in {'(' if lo_open else '['}{lo:g}, {hi:g}]"
    if lo is not None:
        return f"a number {'>' if lo_open else '>='} {lo:g}"
    return f"a number <= {hi:g}"


def _is_instance(value: Any, hint: Any) -> bool:
    origin = typing.get_origin(hint) or hint
    if origin is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if origin is int:
        return (isinstance(value, int) and not isinstance(value, bool)) or \
            (isinstance(value, float) and value.is_integer())
    if origin in (dict, Mapping):
        return isinstance(value, Mapping)
    if origin in (list, tuple):
        return isinstance(value, (list, tuple))
    return isinstance(value, origin)


def _kind(hint: Any) -> str:
    origin = typing.get_origin(hint) or hint
    return {float: "a number", int: "an integer", str: "a string", bool: "true or false", dict: "a mapping",
            Mapping: "a mapping", list: "a list"}.get(origin, getattr(origin, "__name__", str(origin)))
