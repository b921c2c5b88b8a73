"""A new user's first commands: mistakes reported before the heavy imports, kernels cached
in the user's cache folder, and a first run that says it compiles."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from test_cli import GOOD  # a small valid sweep on case118

ROOT = Path(__file__).resolve().parents[1]
#: What the pipeline imports and a config check must not wait for.
HEAVY = ("dask", "distributed", "xarray", "zarr", "pandapower", "numba", "matplotlib", "scipy")


def _python(code: str, env: dict | None = None, cwd: Path | None = None):
    """Run ``code`` in a fresh interpreter with this checkout first on the path."""
    full = {**os.environ, "PYTHONPATH": str(ROOT), **(env or {})}
    full = {k: v for k, v in full.items() if v is not None}
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        env=full,
        cwd=cwd,
        timeout=600,
    )


@pytest.mark.parametrize("command", ["run", "config"])
@pytest.mark.parametrize(
    ("typo", "key"),
    [
        (("sigma: 0.05", "sigam: 0.05"), "noise.sigam"),
        (("realisations: 4", "realisatons: 4"), "simulation.realisatons"),
    ],
    ids=["noise key", "simulation key"],
)
def test_a_config_mistake_is_reported_before_the_pipeline_is_imported(tmp_path, command, typo, key):
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(GOOD.replace(*typo))
    out = _python(
        f"""
        import sys
        from gridnoise.cli import main
        rc = main([{command!r}, {str(cfg)!r}])
        print(rc, *sorted({{m.split(".")[0] for m in sys.modules}} & set({HEAVY!r})))
        """
    )
    assert out.stderr.splitlines() == [f"gridnoise: error: {cfg}: {key}: unknown key"]
    assert out.stdout.split() == ["2"], f"imported before the message: {out.stdout.split()[1:]}"


def test_numba_caches_in_the_user_cache_folder_unless_the_user_chose_one(tmp_path):
    code = (
        "import os, gridnoise, numba; print(os.environ['NUMBA_CACHE_DIR'], numba.config.CACHE_DIR)"
    )
    default = _python(code, {"XDG_CACHE_HOME": str(tmp_path / "xdg"), "NUMBA_CACHE_DIR": None})
    expected = str(tmp_path / "xdg" / "gridnoise" / "numba")
    assert default.stdout.split() == [expected, expected], default.stderr
    chosen = _python(code, {"NUMBA_CACHE_DIR": str(tmp_path / "mine")})
    assert chosen.stdout.split() == [str(tmp_path / "mine")] * 2, chosen.stderr


def test_numba_imported_before_gridnoise_caches_there_too(tmp_path):
    out = _python(
        "import os, numba, gridnoise; print(numba.config.CACHE_DIR)",
        {"XDG_CACHE_HOME": str(tmp_path / "xdg"), "NUMBA_CACHE_DIR": None},
    )
    assert out.stdout.split() == [str(tmp_path / "xdg" / "gridnoise" / "numba")], out.stderr


def test_an_empty_cache_holds_no_kernels(tmp_path):
    out = _python(
        "from gridnoise.dynamics import kernels_cached as k; print(k(['rk4']), k(['ros34pw2']))",
        {"NUMBA_CACHE_DIR": str(tmp_path / "empty")},
    )
    assert out.stdout.split() == ["False", "False"], out.stderr
    assert not (tmp_path / "empty").exists() or not any((tmp_path / "empty").rglob("*.nbi"))


@pytest.mark.slow
def test_the_first_run_says_it_compiles_and_the_second_does_not(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(GOOD)
    env = {"NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    run = f"from gridnoise.cli import main; main(['run', {str(cfg)!r}, '--no-progress', '-o', "
    first = _python(run + f"{str(tmp_path / 'a.zarr')!r}])", env)
    second = _python(run + f"{str(tmp_path / 'b.zarr')!r}])", env)
    said = [line for line in first.stdout.splitlines() if "compiling kernels" in line]
    assert said == ["gridnoise: compiling kernels (first run only, about 25 s)…"], first.stdout
    assert "compiling" not in second.stdout, second.stdout
    assert any((tmp_path / "cache").rglob("_rk4.rk4_block-*.nbi"))


def test_the_moment_kernels_compile_once_whatever_the_centre_and_layout():
    out = _python(
        """
        import numpy as np
        from gridnoise.statistics._moments import MomentAccumulator, _block_moments, _merge_rows
        x = np.random.default_rng(1).standard_normal((50, 4, 3))
        a = MomentAccumulator.from_block(x, axis=0)  # two-pass
        MomentAccumulator.from_block(x, axis=0, centre=a.mean)  # a writable centre
        MomentAccumulator.from_block(x, axis=0, centre=np.zeros(3))  # broadcast, read-only
        a.reduce(0), a.reduce(1), a.merge(a)  # C and (moved axes) F layouts
        print(len(_block_moments.signatures), len(_merge_rows.signatures))
        """
    )
    assert out.stdout.split() == ["1", "1"], out.stderr
