"""`gridnoise config` prints the effective config: every key of the schema, defaults
included, and what it prints is the same config (same results, same store)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from pydantic import BaseModel

from gridnoise.cli import main
from gridnoise.config import parse_config
from gridnoise.jobs import fingerprint
from gridnoise.overrides import dump_config

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
#: the sweep configs (``cluster-slurm.yaml`` is a section to paste into one, not a config)
SWEEPS = sorted(p for p in CONFIGS.glob("*.yaml") if p.name != "cluster-slurm.yaml")
#: keys of a noise sweep, which a disturbance config neither gives nor prints
NOISE_ONLY = {"noise", "sources", "simulation", "theory"} | {
    "observables",
    "thresholds",
    "angle_reference",
}


def _missing(model: BaseModel, shown: object, where: str = "") -> list[str]:
    """Keys of ``model`` with a value (not None) that ``shown`` (the printed YAML) lacks."""
    if not isinstance(shown, dict):
        return [where.rstrip(".") or "<top>"]
    out = []
    skip = NOISE_ONLY if getattr(model, "disturbance", None) is not None else set()
    for name in type(model).model_fields:
        value = getattr(model, name)
        if value is None or name in skip:
            continue
        if name not in shown:
            out.append(f"{where}{name}")
        elif isinstance(value, BaseModel):
            out += _missing(value, shown[name], f"{where}{name}.")
        elif isinstance(value, list):
            for k, v in enumerate(value):
                if isinstance(v, BaseModel):
                    out += _missing(v, shown[name][k], f"{where}{name}.{k}.")
    return out


def test_gridnoise_config_prints_every_key_of_the_quickstart_defaults_included(capsys):
    assert main(["config", str(CONFIGS / "quickstart.yaml"), "-q"]) == 0
    shown = yaml.safe_load(capsys.readouterr().out)
    cfg = parse_config((CONFIGS / "quickstart.yaml").read_text())
    assert _missing(cfg, shown) == []
    # keys a store's fingerprint leaves out at their defaults are shown all the same
    assert shown["observables"] == ["angle"] and shown["angle_reference"] == "mean"
    assert shown["thresholds"] == {"frequency": 0.2, "loading": 1.0}
    assert shown["sources"]["correlation"] == 0.0
    assert shown["sources"]["placement"] == "uniform"


@pytest.mark.parametrize("path", SWEEPS, ids=lambda p: p.stem)
def test_the_printed_config_is_every_key_and_parses_back_to_the_same_store(path):
    cfg = parse_config(path.read_text())
    text = dump_config(cfg)
    assert _missing(cfg, yaml.safe_load(text)) == []
    again = parse_config(text)
    assert again == cfg
    assert fingerprint(again) == fingerprint(cfg)


def test_the_missing_key_finder_sees_a_key_left_out():
    cfg = parse_config((CONFIGS / "quickstart.yaml").read_text())
    shown = yaml.safe_load(dump_config(cfg))
    del shown["sources"]["placement"], shown["thresholds"]
    assert _missing(cfg, shown) == ["sources.placement", "thresholds"]
