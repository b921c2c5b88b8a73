"""The exact theory's cost is bounded for any (m, d, tau0): weak damping is refused, fast.

The oscillatory quadrature needs panels in proportion to the quality factor of the
slowest-decaying oscillation (1/d at fixed m); past MAX_PANELS it stops with the reason
within the time of MAX_PANELS loop steps, and uniform profiles past the bound are refused
when the config is checked, before anything is written.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from theory_helpers import levy_rates, random_laplacian

from gridnoise.theory import _exact, quadrature_panels_bound, stationary_cumulants
from gridnoise.theory._quadrature import MAX_PANELS, QuadratureCostError

REPO = Path(__file__).resolve().parents[1]


def _panels(monkeypatch, L, m, d, tau0=0.2):
    seen = []
    original = _exact.gauss_legendre_panels

    def spy(breaks, n):
        seen.append(len(breaks) - 1)
        return original(breaks, n)

    monkeypatch.setattr(_exact, "gauss_legendre_panels", spy)
    stationary_cumulants(L, m, d, [0, 3], tau0, levy_rates(tau0), tol=1e-6)
    return seen[0]


@pytest.mark.parametrize("d", [0.5, 0.05, 0.01])
def test_the_panel_bound_holds_on_case118(monkeypatch, operating_point, d):
    L = operating_point("case118").laplacian
    used = _panels(monkeypatch, L, 1.0, d)
    bound = quadrature_panels_bound(L, 1.0, d, 1e-6)
    assert used <= bound <= 2.0 * used  # an upper bound, and not a loose one


def _no_quadrature(monkeypatch) -> list:
    """Record every panel rule built: a refusal "at once" is one before any quadrature."""
    built: list = []
    original = _exact.gauss_legendre_panels

    def spy(breaks, n):
        built.append(len(breaks) - 1)
        return original(breaks, n)

    monkeypatch.setattr(_exact, "gauss_legendre_panels", spy)
    return built


@pytest.mark.parametrize("d", [1e-12, 1e-6, 1e-4])
def test_weak_uniform_damping_stops_at_once_with_the_reason(monkeypatch, operating_point, d):
    L = operating_point("case118").laplacian
    built = _no_quadrature(monkeypatch)
    with pytest.raises(
        QuadratureCostError,
        match=r"more than the 200000 allowed; the slowest "
        r"oscillating mode decays at .* 1/s \(quality factor up to",
    ):
        stationary_cumulants(L, 1.0, d, [0, 3], 0.2, levy_rates(0.2), tol=1e-6)
    assert built == []  # refused while placing the panels, before evaluating any


def test_weak_inhomogeneous_damping_stops_at_once_too(monkeypatch):
    """The general (state-space) route: no uniform bound, the quadrature guard decides."""
    L = 3000.0 * random_laplacian(3, 12)  # stiff lines: fast oscillations
    rng = np.random.default_rng(4)
    m, d = rng.uniform(0.5, 2.0, 12), rng.uniform(1e-3, 2e-3, 12)
    built = _no_quadrature(monkeypatch)
    with pytest.raises(QuadratureCostError, match="damping is too small"):
        stationary_cumulants(L, m, d, [0], 0.5, levy_rates(0.5), tol=1e-6)
    assert built == []


def test_the_bound_is_zero_without_oscillations():
    L = random_laplacian(1, 8)
    assert quadrature_panels_bound(L, 0.0, 1.0) == 0.0
    assert quadrature_panels_bound(L, 1e-6, 1.0) == 0.0  # overdamped: gamma^2 > lambda/m
    assert math.isfinite(quadrature_panels_bound(L, 1.0, 1e-300))


def test_the_quickstart_with_tiny_damping_is_refused_before_anything_is_written(tmp_path):
    text = (REPO / "configs" / "quickstart.yaml").read_text()
    cfg = tmp_path / "q.yaml"
    cfg.write_text(
        text.replace(
            "{profile: homogeneous, m: 1.0, d: 0.5}", "{profile: homogeneous, m: 1.0, d: 1.0e-12}"
        )
    )
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "gridnoise",
            "run",
            str(cfg),
            "-o",
            str(tmp_path / "q.zarr"),
            "--no-progress",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 2
    (line,) = out.stderr.strip().splitlines()
    assert line.startswith("gridnoise: error: inertia.0: damping d = 1e-12 pu s with m = 1 ")
    assert f"(at most {MAX_PANELS}); use d >= 0.00055 pu s at this m" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["q.yaml"]
