"""The cart beams as linear modal superelements against the floating-frame (FFRF) reference,
and the wheel-rail law that exudyn evaluates in C++."""

from __future__ import annotations

import numpy as np
import pytest

from spreadsim.multibody.flexbody import load_flexible_beam, truncate_beam
from spreadsim.multibody.model import build_model, unilateral_contact
from spreadsim.multibody.simulate import simulate_multibody

from .test_multibody_helpers import scenario, small_modal_file


@pytest.fixture(scope="module")
def beam(tmp_path_factory):
    path, _ = small_modal_file(tmp_path_factory.getbasetemp())
    s = scenario()
    mb = s.multibody
    return truncate_beam(load_flexible_beam(path), mb.beam_modes, mb.beam_static_correction, mb.beam_static_tolerance)


def _linearized(beam, formulation: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    import exudyn as exu

    model = build_model(scenario(f"multibody.beam_formulation={formulation}"), [beam, beam])
    model.mbs.Assemble()
    return tuple(model.mbs.ComputeLinearizedSystem(exu.SimulationSettings(), projectIntoConstraintNullspace=False)[:3])


def test_superelement_matrices_equal_the_ffrf_body_at_rest(beam):
    """At the undeformed, unrotated reference the constant inertia, stiffness and damping of
    the superelement are exudyn's FFRF mass matrix and forces linearized there."""
    ffrf = _linearized(beam, "ffrf")
    modal = _linearized(beam, "modal")
    for name, a, b in zip("MKD", ffrf, modal):
        assert np.abs(a - b).max() <= 1e-10 * np.abs(a).max(), name


def test_reference_weight_is_the_lumped_weight(beam):
    """The generalized weight's force part is m g, its moment is c x m g, and its modal part
    is the work of the vertex weights on each basis vector."""
    g = np.array([0.0, 0.0, -9.81])
    w = beam.reference_gravity(g)
    assert w[:3] == pytest.approx(beam.mass * g)
    com = (beam.node_mass @ beam.nodes) / beam.mass
    assert w[3:6] == pytest.approx(np.cross(com, beam.mass * g))
    uz = beam.mode_basis[2::3]  # vertical displacement of every vertex per basis vector
    assert w[6:] == pytest.approx(uz.T @ (beam.node_mass * g[2]), rel=1e-12, abs=1e-9)


def _paper_move(beam, formulation: str, step: float) -> dict[str, float]:
    s = scenario(
        "simulation.t_end=20",
        "simulation.output_dt=0.01",
        f"multibody.beam_formulation={formulation}",
        f"multibody.time_step={step}",
    )
    result = simulate_multibody(s, [beam, beam])
    t, theta = result.dataset["t"].values, result.dataset["theta_x"].values
    after = t > 12.5  # the move (0.5 s start, 11 s long) is over
    i = np.flatnonzero(np.sign(theta[after][:-1]) * np.sign(theta[after][1:]) < 0)
    return {
        "deflection": result.summary.max_beam_deflection_m,
        "sway peak": result.summary.peak_theta_x_rad,
        "sway period": 2.0 * float(np.mean(np.diff(t[after][i]))),
        "rack force peak": max(result.summary.max_rack_force_N.values()),
    }


@pytest.mark.slow
def test_modal_superelement_within_one_percent_of_ffrf_on_the_paper_move(beam):
    """The paper's 4 m trolley move: the superelement at the default step against the FFRF
    body at a 2 ms step agree within 1 % in the largest rail deflection, the sway peak and
    period and the peak rack force."""
    default = scenario().multibody.time_step
    modal = _paper_move(beam, "modal", default)
    ffrf = _paper_move(beam, "ffrf", 0.002)
    for key, ref in ffrf.items():
        assert modal[key] == pytest.approx(ref, rel=0.01), key


@pytest.mark.parametrize(
    ("gap", "speed", "normal"),
    [(-1e-4, 0.0, -1e5), (1e-4, 0.0, 0.0), (-1e-6, 1.0, 0.0), (-1e-4, -1.0, -2e5)],
    ids=["compressed", "lifted", "damper-would-pull", "compressed-and-closing"],
)
def test_unilateral_law_pushes_only(gap, speed, normal):
    """Normal force in compression only: zero when the wheel is above the rail or when the
    damper would pull it down; lateral and X parts are linear springs-dampers."""
    f = unilateral_contact(
        None, 0.0, 0, [0.1, 0.2, gap], [0.5, -0.5, speed], [1.0, 2.0, 1e9], [3.0, 4.0, 1e5], [0.0, 0.0, 0.0]
    )
    assert [float(v) for v in f] == pytest.approx([0.1 + 1.5, 0.4 - 2.0, normal])


def test_skew_rows_equals_exudyn_skew_matrices():
    """The vectorized skew matrices equal exudyn's ComputeSkewMatrix (vector and matrix
    forms) and give the cross product node by node."""
    from exudyn.rigidBodyUtilities import ComputeSkewMatrix

    from spreadsim.multibody.flexbody import skew_rows

    rng = np.random.default_rng(3)
    a = rng.normal(size=(12, 5))
    assert np.array_equal(skew_rows(a), ComputeSkewMatrix(a))
    assert np.array_equal(skew_rows(a[:, :1]), ComputeSkewMatrix(a[:, 0]))
    w = rng.normal(size=3)
    assert skew_rows(a[:3, :1]) @ w == pytest.approx(np.cross(a[:3, 0], w))
