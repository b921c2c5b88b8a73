"""Command-line overrides of a sweep config: ``key=value`` with dotted keys and YAML values.

``gridnoise run CONFIG noise.tau0=[1,2] simulation.realisations=32`` runs the config as if
its file said so. Keys are dotted paths into the YAML mapping (``inertia.0.m`` indexes the
list of inertia entries); values are YAML (``[1,2]``, ``32``, ``false``, ``null``, ``text``).
The result is validated by the same schema as a file (:func:`gridnoise.config.parse_config`),
so a bad key or value is one line naming the key.

Examples
--------
>>> text = "seed: 1\\nnoise: {sigma: 0.1, tau0: [0.5]}\\n"
>>> print(apply_overrides(text, ["noise.tau0=[1, 2]", "seed=7"]), end="")
seed: 7
noise:
  sigma: 0.1
  tau0: [1, 2]
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel
from pydantic_core import to_jsonable_python

from gridnoise.config import (
    OBSERVABLE_DEFAULTS,
    ConfigError,
    RefusedYAML,
    SweepConfig,
    load_config,
    load_yaml,
    parse_config,
    read_config_text,
    read_mapping,
)

__all__ = ["apply_overrides", "dump_config", "load_effective", "parse_override", "path_values"]

#: Keys of a noise config that a disturbance config does not use (and must not give).
_NOISE_ONLY = ("noise", "sources", "simulation", "theory", *OBSERVABLE_DEFAULTS)
#: ``null`` values that are a choice, not an absence: dt null is the per-job accuracy rule.
_MEANINGFUL_NULLS = ("simulation.dt", "disturbance.dt")


def parse_override(item: str) -> tuple[list[str], Any]:
    """``"a.b.0=value"`` → ``(["a", "b", "0"], parsed YAML value)``.

    Raises
    ------
    ConfigError
        If the item has no ``=``, an empty key part, or a value that is not YAML.
    """
    key, sep, raw = item.partition("=")
    parts = key.strip().split(".")
    if not sep or not all(p.strip() for p in parts):
        raise ConfigError(
            f"override {item!r}: expected KEY=VALUE with a dotted key, "
            "e.g. noise.tau0=[1,2] or simulation.realisations=32"
        )
    try:
        value = load_yaml(raw) if raw.strip() else None
    except RefusedYAML as exc:  # past a limit, or a key given twice
        raise ConfigError(f"override {key}: {exc}") from None
    except yaml.YAMLError as exc:
        shown = raw if len(raw) <= 60 else raw[:57] + "..."
        raise ConfigError(
            f"override {key}: value {shown!r} is not valid YAML ({getattr(exc, 'problem', exc)})"
        ) from None
    return [p.strip() for p in parts], value


def _set(data: dict, parts: list[str], value: Any, key: str) -> None:
    node: Any = data
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        where = ".".join(parts[:depth]) or "the config"
        if isinstance(node, list):
            if not part.lstrip("-").isdigit() or not -len(node) <= int(part) < len(node):
                raise ConfigError(
                    f"override {key}: {where} has {len(node)} entries; "
                    f"{part!r} is not an index 0..{len(node) - 1}"
                )
            part = int(part)
        elif not isinstance(node, dict):
            raise ConfigError(f"override {key}: {where} is a value ({node!r}), not a mapping")
        if last:
            node[part] = value
        else:
            if isinstance(node, dict) and node.get(part) is None:
                node[part] = {}  # a new section: the schema judges its keys
            node = node[part]


def apply_overrides(text: str, overrides: Sequence[str], source: str = "<config>") -> str:
    """The effective YAML text: ``text`` with ``key=value`` overrides applied in order.

    Without overrides the text is returned unchanged (comments and layout kept).

    Parameters
    ----------
    text : str
        YAML text of a sweep config.
    overrides : sequence of str
        ``KEY=VALUE`` items (dotted keys, YAML values).
    source : str
        Name of the text in error messages (the file path).

    Raises
    ------
    ConfigError
        For a malformed override or text that is not a YAML mapping. The effective text
        still needs :func:`gridnoise.config.parse_config` to be validated.
    """
    if not overrides:
        return text
    data = read_mapping(text, source)  # one line for bad YAML, a repeated key, no mapping
    before = path_values(data)
    for item in overrides:
        parts, value = parse_override(item)
        _set(data, parts, value, ".".join(parts))
    for where, value in path_values(data).items():  # a command line's paths: from the shell
        if before.get(where) != value and not Path(value).expanduser().is_absolute():
            _set(data, list(where), str(Path.cwd() / Path(value).expanduser()), ".".join(where))
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None)


def path_values(data: Any) -> dict[tuple[str, ...], str]:
    """The file paths of a config mapping, by location: ``grid.file`` (``pandapower``,
    ``pypsa``) and every inertia entry's ``path``, where given as text.

    Examples
    --------
    >>> path_values({"grid": {"file": "x.m"}, "inertia": [{"profile": "file", "path": "m.csv"}]})
    {('grid', 'file'): 'x.m', ('inertia', '0', 'path'): 'm.csv'}
    """
    out: dict[tuple[str, ...], str] = {}
    if not isinstance(data, dict):
        return out
    grid = data.get("grid")
    if isinstance(grid, dict):
        for key in ("file", "pandapower", "pypsa"):
            if isinstance(grid.get(key), str):
                out["grid", key] = grid[key]
    inertia = data.get("inertia")
    entries = [inertia] if isinstance(inertia, dict) else inertia
    if isinstance(entries, list):
        for k, entry in enumerate(entries):
            if isinstance(entry, dict) and isinstance(entry.get("path"), str):
                where = (
                    ("inertia", "path")
                    if isinstance(inertia, dict)
                    else ("inertia", str(k), "path")
                )
                out[where] = entry["path"]
    return out


def load_effective(path: str | Path, overrides: Sequence[str] = ()) -> tuple[SweepConfig, str]:
    """Read a config file, apply ``overrides``, validate: ``(config, effective text)``.

    The file need not be valid on its own: only the effective config is validated. A
    relative path in the file is read from the file's folder; one given in an override
    (``grid.file=x.m``), from the current folder, as a shell user expects: the effective
    text holds it absolute.
    """
    p = Path(path)
    if not overrides:
        return load_config(p)
    text = read_config_text(p)  # one line for an unreadable, huge or non-UTF-8 file
    effective = apply_overrides(text, overrides, str(p))
    return parse_config(effective, f"{p} with overrides", base=p.absolute().parent), effective


def dump_config(cfg: SweepConfig) -> str:
    """Every key of a validated config with its effective value (defaults included), as YAML.

    Parsing the output gives the same config back. Keys of the other job kind are left out
    (a disturbance config has no noise keys, a noise config no ``disturbance``); unset
    optional keys (``null``) are left out except where they mean something
    (``simulation.dt: null``: the accuracy rule per job). Keys that the config's own
    serialisation leaves out at their defaults, so that a store's fingerprint does not
    change when a key is added (``observables``, ``sources.correlation``, …), are shown.
    """
    data = _without_nulls(_with_defaults(cfg, cfg.model_dump(mode="json")), "")
    for k in _NOISE_ONLY if cfg.disturbance is not None else ():
        data.pop(k, None)
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None)


def _with_defaults(model: BaseModel, data: dict) -> dict:
    """``data`` (``model``'s dump) with every field of ``model`` in field order: the ones
    its serialiser left out put back with their values; nested models likewise."""
    out = {}
    for name in type(model).model_fields:
        value = getattr(model, name)
        if name not in data:
            out[name] = to_jsonable_python(value)
        elif isinstance(value, BaseModel) and isinstance(data[name], dict):
            out[name] = _with_defaults(value, data[name])
        elif isinstance(value, list) and isinstance(data[name], list):
            out[name] = [
                _with_defaults(v, d) if isinstance(v, BaseModel) and isinstance(d, dict) else d
                for v, d in zip(value, data[name], strict=True)
            ]
        else:
            out[name] = data[name]
    return out


def _without_nulls(value: Any, where: str) -> Any:
    if isinstance(value, dict):
        return {
            k: _without_nulls(v, f"{where}{k}.")
            for k, v in value.items()
            if v is not None or f"{where}{k}" in _MEANINGFUL_NULLS
        }
    if isinstance(value, list):
        return [_without_nulls(v, where) for v in value]
    return value
