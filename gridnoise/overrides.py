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

from gridnoise.config import (
    ConfigError,
    RefusedYAML,
    SweepConfig,
    load_config,
    load_yaml,
    parse_config,
    read_config_text,
    read_mapping,
)

__all__ = ["apply_overrides", "dump_config", "load_effective", "parse_override"]

#: Keys of a noise config that a disturbance config does not use (and must not give).
_NOISE_ONLY = ("noise", "sources", "simulation", "theory")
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
    for item in overrides:
        parts, value = parse_override(item)
        _set(data, parts, value, ".".join(parts))
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None)


def load_effective(path: str | Path, overrides: Sequence[str] = ()) -> tuple[SweepConfig, str]:
    """Read a config file, apply ``overrides``, validate: ``(config, effective text)``.

    The file need not be valid on its own: only the effective config is validated.
    """
    p = Path(path)
    if not overrides:
        return load_config(p)
    text = read_config_text(p)  # one line for an unreadable, huge or non-UTF-8 file
    effective = apply_overrides(text, overrides, str(p))
    return parse_config(effective, f"{p} with overrides"), effective


def dump_config(cfg: SweepConfig) -> str:
    """Every key of a validated config with its effective value (defaults included), as YAML.

    Parsing the output gives the same config back. Keys of the other job kind are left out
    (a disturbance config has no noise keys, a noise config no ``disturbance``); unset
    optional keys (``null``) are left out except where they mean something
    (``simulation.dt: null``: the accuracy rule per job).
    """
    data = _without_nulls(cfg.model_dump(mode="json"), "")
    for k in _NOISE_ONLY if cfg.disturbance is not None else ():
        data.pop(k, None)
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None)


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
