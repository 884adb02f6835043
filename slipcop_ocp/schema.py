"""The JSON Schemas of ``solution.json`` and of a ``sweep.csv`` row, and a small
validator for the part of JSON Schema they use (no dependency).

The schemas ship with the package (``slipcop_ocp/schemas/solution.schema.json``,
``sweep_row.schema.json``, ``atlas.schema.json``) and are described in
``docs/outputs.md``; a ``sweep.csv`` row is read into JSON values by :func:`typed_row`.
:func:`validate` understands the keywords ``type`` (one name or a list), ``const``,
``enum``, ``required``, ``properties``, ``additionalProperties`` (a boolean or a schema), ``items``,
``minItems``, ``maxItems``, ``minimum``, ``exclusiveMinimum`` and ``pattern`` (a
regular expression a string must match from its start); any other keyword is
refused so that the schema cannot silently say more than is checked.
"""

from __future__ import annotations

import json
import math
import re
from functools import cache
from importlib import resources

KNOWN = {"$schema", "$id", "title", "description", "type", "const", "enum", "required",
         "properties", "additionalProperties", "items", "minItems", "maxItems", "minimum",
         "exclusiveMinimum", "pattern"}
_TYPES = {
    "object": lambda v: isinstance(v, dict),
    "array": lambda v: isinstance(v, list),
    "string": lambda v: isinstance(v, str),
    "boolean": lambda v: isinstance(v, bool),
    "null": lambda v: v is None,
    "integer": lambda v: isinstance(v, int) and not isinstance(v, bool),
    "number": lambda v: (isinstance(v, (int, float)) and not isinstance(v, bool)
                         and math.isfinite(v)),
}


@cache
def _load(name: str) -> str:
    return resources.files("slipcop_ocp").joinpath("schemas", name).read_text()


def solution_schema() -> dict:
    """The JSON Schema of ``solution.json`` (a fresh copy)."""
    return json.loads(_load("solution.schema.json"))


def provenance_schema() -> dict:
    """The JSON Schema of ``provenance.json`` (and of ``provenance`` in ``solution.json``)."""
    return json.loads(_load("provenance.schema.json"))


def sweep_row_schema() -> dict:
    """The JSON Schema of one ``sweep.csv`` row (a fresh copy), its cells read by
    :func:`typed_row`."""
    return json.loads(_load("sweep_row.schema.json"))


def atlas_schema() -> dict:
    """The JSON Schema of ``atlas.json`` (``slipcop-ocp atlas``; a fresh copy)."""
    return json.loads(_load("atlas.schema.json"))


def typed_row(row: dict, schema: dict) -> dict:
    """A CSV row (strings) as JSON values by the types ``schema`` gives each column: an
    empty cell is null, ``True``/``False`` a boolean, an integer or a number as such;
    columns the schema does not name stay strings. A cell that does not parse stays a
    string, so :func:`validate` reports it."""
    props = schema.get("properties", {})
    out = {}
    for name, text in row.items():
        types = props.get(name, {}).get("type", "string")
        types = types if isinstance(types, list) else [types]
        out[name] = _cell(text, types)
    return out


def _cell(text, types):
    if text in ("", None):
        return None
    if "boolean" in types and text in ("True", "False"):
        return text == "True"
    try:
        if "integer" in types and float(text) == int(float(text)):
            return int(float(text))
        if "number" in types:
            return float(text)
    except (ValueError, OverflowError):
        pass
    return text


def _same(a, b) -> bool:
    # JSON equality: 1 == 1.0, but True is not 1
    return type(a) is type(b) or (_TYPES["number"](a) and _TYPES["number"](b)) and a == b


def validate(instance, schema: dict, path: str = "$") -> list:
    """Errors of ``instance`` against ``schema``, each naming its place (``$.a.b[2]``).

    Returns
    -------
    list of str
        Empty when the instance is valid.
    """
    unknown = set(schema) - KNOWN
    if unknown:
        raise ValueError(f"schema at {path} uses unsupported keywords {sorted(unknown)}")
    errors = []
    if "type" in schema:
        types = schema["type"] if isinstance(schema["type"], list) else [schema["type"]]
        if not any(_TYPES[t](instance) for t in types):
            return [f"{path}: expected {' or '.join(types)}, got {_describe(instance)}"]
    if "const" in schema and not (_same(instance, schema["const"])
                                  and instance == schema["const"]):
        errors.append(f"{path}: expected {schema['const']!r}, got {_describe(instance)}")
    if "enum" in schema and not any(_same(instance, e) and instance == e
                                    for e in schema["enum"]):
        errors.append(f"{path}: expected one of {schema['enum']!r}, got "
                      f"{_describe(instance)}")
    if "pattern" in schema and isinstance(instance, str) and not re.search(schema["pattern"],
                                                                          instance):
        errors.append(f"{path}: {instance!r} does not match {schema['pattern']!r}")
    if _TYPES["number"](instance):
        if "minimum" in schema and instance < schema["minimum"]:
            errors.append(f"{path}: {instance!r} < minimum {schema['minimum']!r}")
        if "exclusiveMinimum" in schema and instance <= schema["exclusiveMinimum"]:
            errors.append(f"{path}: {instance!r} <= exclusive minimum "
                          f"{schema['exclusiveMinimum']!r}")
    if isinstance(instance, dict):
        for name in schema.get("required", ()):
            if name not in instance:
                errors.append(f"{path}: missing required field '{name}'")
        props = schema.get("properties", {})
        extra = schema.get("additionalProperties", True)
        for name, value in instance.items():
            where = f"{path}.{name}"
            if name in props:
                errors += validate(value, props[name], where)
            elif extra is False:
                errors.append(f"{where}: unknown field")
            elif isinstance(extra, dict):
                errors += validate(value, extra, where)
    if isinstance(instance, list):
        if "minItems" in schema and len(instance) < schema["minItems"]:
            errors.append(f"{path}: {len(instance)} items < {schema['minItems']}")
        if "maxItems" in schema and len(instance) > schema["maxItems"]:
            errors.append(f"{path}: {len(instance)} items > {schema['maxItems']}")
        if "items" in schema:
            for i, value in enumerate(instance):
                errors += validate(value, schema["items"], f"{path}[{i}]")
    return errors


def _describe(v) -> str:
    text = json.dumps(v) if not isinstance(v, float) or math.isfinite(v) else repr(v)
    return f"{type(v).__name__} {text[:60]}"


__all__ = ["atlas_schema", "solution_schema", "sweep_row_schema", "typed_row", "validate"]
