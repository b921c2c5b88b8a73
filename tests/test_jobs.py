"""The job kinds behind one protocol, the dataset contract they follow, and the pipeline."""

import textwrap

import numpy as np
import pytest

import gridnoise.job
from gridnoise import contract
from gridnoise.config import SweepConfig, parse_config
from gridnoise.jobs import JobKind, context, disturbance, kind_for, noise, prepare_sweep
from gridnoise.jobs.noise import NoisePoint, noise_for

NOISE = textwrap.dedent("""\
    name: kinds
    seed: 3
    grid: {case: case118}
    inertia: [{profile: homogeneous, m: 1.0, d: 0.5}]
    noise: {model: levy, sigma: 0.05, skewness: [-0.5, 0.5], kurtosis: [1.0, 3.0], tau0: [0.2, 5.0]}
    sources: {n_sources: [2], placements: 2}
    simulation: {duration: 10.0, burn_in: 1.0, realisations: 2, observe: [69], record_noise: 8}
    theory: {green_functions: true}
    report: {map: true}
    """)
DISTURBANCE = textwrap.dedent("""\
    name: wave
    seed: 1
    grid: {case: case118}
    inertia: [{profile: homogeneous, m: 1.0, d: 0.5}]
    disturbance: {bus: 69, delta_p: 200.0, at: 0.05, window: 0.25, duration: 0.55, dt: 0.005}
    """)


@pytest.fixture(scope="module")
def prepared(tmp_path_factory):
    root = tmp_path_factory.mktemp("kinds")
    out = {}
    for name, text in (("noise", NOISE), ("disturbance", DISTURBANCE)):
        (root / f"{name}.yaml").write_text(text)
        out[name] = prepare_sweep(root / f"{name}.yaml")
    return out


def test_the_kind_is_chosen_once_from_the_config():
    assert kind_for(parse_config(NOISE)) is noise
    assert kind_for(parse_config(DISTURBANCE)) is disturbance


@pytest.mark.parametrize("kind", [noise, disturbance])
def test_each_kind_module_has_every_function_of_the_protocol(kind):
    members = [m for m in vars(JobKind) if not m.startswith("_")]
    assert set(members) == {
        "build_space",
        "validate_for_grid",
        "job_template",
        "store_depends_on",
        "store_attrs",
        "job_cost",
        "schemes",
        "run",
    }
    assert all(callable(getattr(kind, m)) for m in members)
    assert kind.run is kind.run_job  # workers get run_job by reference


def test_gridnoise_job_re_exports_the_noise_kind():
    for name in gridnoise.job.__all__:
        assert hasattr(gridnoise.job, name)
    assert gridnoise.job.run_job is noise.run_job
    assert gridnoise.job.job_template is noise.job_template
    assert gridnoise.job.context is context


@pytest.mark.parametrize("name", ["noise", "disturbance"])
def test_templates_name_dims_units_and_long_names_as_the_contract(prepared, name):
    template = prepared[name].template
    for var, da in template.data_vars.items():
        spec = (
            contract.DISTURBANCE_DISTANCE
            if (name, var) == ("disturbance", "distance")
            else contract.VARIABLES[var]
        )
        assert da.dims == spec.dims, var
        assert da.attrs.get("units") == spec.units, var
        assert da.attrs["long_name"].startswith(spec.long_name.split("{")[0]), var
    assert template["node"].attrs == contract.NODE_ATTRS


def test_a_noise_store_holds_every_optional_group_its_config_asks_for(prepared):
    names = set(prepared["noise"].template.data_vars)
    assert (
        set(contract.SIMULATED + contract.THEORY + contract.GREEN + contract.MAP_VARIABLES) <= names
    )
    assert {"histogram", "histogram_edges", "noise_series", "noise_dt"} <= names
    assert prepared["noise"].space.dims == contract.JOB_DIMS
    assert prepared["disturbance"].space.dims == contract.DISTURBANCE_DIMS


def test_per_tau0_parameters_come_with_the_axis_position(prepared):
    cfg, space = prepared["noise"].cfg, prepared["noise"].space
    for k, tau0 in enumerate(cfg.noise.tau0):
        point = space.job((0, k, 0, 0)).params["tau0"]
        assert point == tau0 and point.index == k
        assert noise_for(cfg, point).kurtosis == cfg.noise.kurtosis[k]
    # the position decides, not the nearest float: tau0 = 0.2 at position 1 gets a4 = 3
    assert noise_for(cfg, NoisePoint(0.2, 1)).kurtosis == 3.0
    assert space["tau0"].coordinate().tolist() == [0.2, 5.0]  # plain floats in the store


def test_prepare_sweep_validates_the_config_once(tmp_path, monkeypatch):
    path = tmp_path / "kinds.yaml"
    path.write_text(NOISE)
    calls = []
    validate = SweepConfig.model_validate
    monkeypatch.setattr(
        SweepConfig, "model_validate", lambda data, **kw: calls.append(1) or validate(data, **kw)
    )
    prepare_sweep(path)
    assert len(calls) == 1


def test_a_worker_parses_the_job_config_once_per_process(prepared):
    job_fn, space = prepared["noise"].job_fn, prepared["noise"].space
    context.cache_clear()
    a = job_fn(space.job(0).params, space.job(0).seed)
    b = job_fn(space.job(1).params, space.job(1).seed)
    info = context.cache_info()
    assert (info.misses, info.hits) == (1, 1)
    assert np.all(np.isfinite(a.variance)) and np.all(np.isfinite(b.theory_variance))


def test_each_kind_names_the_schemes_its_jobs_integrate_with(prepared, tmp_path):
    from gridnoise.dynamics import Scheme

    for name in ("noise", "disturbance"):  # homogeneous case118: RK4 is stable
        p = prepared[name]
        assert kind_for(p.cfg).schemes(p.cfg, p.ctx) == {Scheme.RK4}, name
    stiff = tmp_path / "stiff.yaml"
    stiff.write_text(NOISE.replace("realisations: 2,", "realisations: 2, scheme: stiff,"))
    p = prepare_sweep(stiff)
    assert noise.schemes(p.cfg, p.ctx) == {Scheme.ROS34PW2}
    theory_only = tmp_path / "theory.yaml"
    theory_only.write_text(NOISE.split("simulation:")[0] + "simulation: false\n")
    p = prepare_sweep(theory_only)
    assert noise.schemes(p.cfg, p.ctx) == set()
