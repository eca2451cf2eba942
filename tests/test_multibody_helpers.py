"""Shared builders of the multibody tests (a small modal file made once per session), and
checks of the flexible-beam data the multibody model reads from it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from spreadsim.scenario import BeamMesh, Scenario, load_scenario
from spreadsim.section import section_properties

#: overrides of the small beam used by the multibody tests: 16 elements of 0.5 m and a rail
#: station at every element boundary, 8 fixed-interface modes
SMALL_BEAM = ["machine.beams.cb_modes=8", "machine.beams.interface_stations=15"]
SMALL_MESH = BeamMesh(elements_along=16, flange_elements_width=2, web_elements_height=2, thickness_elements=1)


_CACHE: dict[str, tuple[Path, object]] = {}


def small_modal_file(base: Path) -> tuple[Path, object]:
    """Modal file of the small paper beam in ``base`` and its FE analysis (made once per process)."""
    from spreadsim.fem.beam import beam_modes
    from spreadsim.stages.fem import write_beam_outputs

    if "small" not in _CACHE:
        folder = base / "mb_beam"
        folder.mkdir(parents=True, exist_ok=True)
        result = beam_modes(load_scenario(None, SMALL_BEAM), mesh_request=SMALL_MESH)
        write_beam_outputs(result, folder, plots=False)
        _CACHE["small"] = (folder / "beam_modal.npz", result)
    return _CACHE["small"]


def scenario(*overrides: str) -> Scenario:
    return load_scenario(None, SMALL_BEAM + list(overrides))


@pytest.fixture(scope="module")
def modal(tmp_path_factory):
    path, _ = small_modal_file(tmp_path_factory.getbasetemp())
    return path


def test_beam_mass_and_centroid_from_the_lumped_vertices(modal):
    """Vertex masses lumped from the hexahedra sum to rho A L; the centre of mass is the
    section centroid at mid-span."""
    from spreadsim.multibody.flexbody import load_flexible_beam

    s = scenario()
    fb = load_flexible_beam(modal)
    props = section_properties(s.machine.beams.section)
    assert fb.mass == pytest.approx(s.machine.beams.material.rho * props.area * s.machine.beams.span, rel=1e-9)
    inv = fb.ffrf_invariants()
    assert np.asarray(inv["centerOfMass"]) == pytest.approx(
        [s.machine.beams.span / 2, props.centroid_y, props.centroid_z], abs=1e-9
    )
    # supports applied: no rigid-body motion left in the reduced stiffness
    w = np.linalg.eigvalsh(fb.K)
    assert w.min() > 1e-6 * w.max()


def test_rail_weights_interpolate_linearly(modal):
    from spreadsim.multibody.flexbody import load_flexible_beam

    fb = load_flexible_beam(modal)
    nodes, w = fb.rail_weights(1.2)
    assert w.sum() == pytest.approx(1.0)
    assert float(w @ fb.nodes[nodes, 0]) == pytest.approx(1.2)
    assert np.allclose(fb.nodes[nodes, 2], fb.rail_z)


def test_truncated_beam_keeps_the_static_rail_deflection_and_the_low_modes(modal):
    """Modal truncation augmented with the rail stations' residual static shapes: the static
    deflection under a wheel load anywhere on the rail and the kept modes' frequencies equal
    those of the full Craig-Bampton basis; plain truncation misses the local rail compliance."""
    import scipy.linalg as sla

    from spreadsim.multibody.flexbody import load_flexible_beam, truncate_beam

    full = load_flexible_beam(modal)
    n_modes = 4

    def compliance(fb, x, component):
        nodes, w = fb.rail_weights(x)
        shape = w @ fb.mode_basis[3 * nodes + component]
        return float(shape @ np.linalg.solve(fb.K, shape))

    xs = np.linspace(0.1, full.span - 0.1, 37)
    corrected = truncate_beam(full, n_modes, "yz")
    plain = truncate_beam(full, n_modes, "")
    assert corrected.n_q < full.n_q and plain.n_q == n_modes
    for comp in (1, 2):
        exact = np.array([compliance(full, x, comp) for x in xs])
        assert np.array([compliance(corrected, x, comp) for x in xs]) == pytest.approx(exact, rel=1e-8)
        plain_error = np.max(np.abs(np.array([compliance(plain, x, comp) for x in xs]) / exact - 1.0))
        assert plain_error > 0.01
    f_full = np.sqrt(sla.eigh(full.K, full.M, eigvals_only=True)[:n_modes])
    f_red = np.sqrt(np.diag(corrected.K)[:n_modes] / np.diag(corrected.M)[:n_modes])
    assert f_red == pytest.approx(f_full, rel=1e-8)
    assert corrected.M == pytest.approx(np.eye(corrected.n_q), abs=1e-9)
    # stress recovery follows the basis: the same physical deflection gives the same stress
    q_full = np.linalg.solve(full.K, full.mode_basis[3 * full.rail_nodes[5] + 2].mean(axis=0))
    q_red = np.linalg.solve(corrected.K, corrected.mode_basis[3 * corrected.rail_nodes[5] + 2].mean(axis=0))
    assert corrected.cb_stress @ q_red == pytest.approx(
        full.cb_stress @ q_full, rel=1e-6, abs=1e-3 * np.abs(full.cb_stress @ q_full).max()
    )
    with pytest.raises(Exception, match="beam_modes"):
        truncate_beam(full, full.n_q + 1)


def test_truncated_beam_to_a_static_tolerance_keeps_fewer_shapes_within_it(modal):
    """With a compliance tolerance the residual shapes are kept by strain energy until every
    rail station's static compliance is within the tolerance of the full basis: fewer
    coordinates than the exact correction (and no more for a looser tolerance), the
    shortfall at most the tolerance."""
    from spreadsim.multibody.flexbody import load_flexible_beam, truncate_beam

    full = load_flexible_beam(modal)
    exact = truncate_beam(full, 4, "yz", 0.0)
    tol = 0.02
    loose = truncate_beam(full, 4, "yz", tol)
    assert loose.n_q < exact.n_q
    worst = 0.0
    for comp in (1, 2):
        for st in range(full.rail_nodes.shape[0]):
            rows = 3 * full.rail_nodes[st] + comp
            f_full, f_red = full.mode_basis[rows].mean(axis=0), loose.mode_basis[rows].mean(axis=0)
            c_full = f_full @ np.linalg.solve(full.K, f_full)
            if c_full > 0:
                worst = max(worst, 1.0 - (f_red @ np.linalg.solve(loose.K, f_red)) / c_full)
    assert worst <= tol + 1e-12
    assert truncate_beam(full, 4, "yz", 0.3).n_q <= loose.n_q <= truncate_beam(full, 4, "yz", tol / 10).n_q <= exact.n_q
    with pytest.raises(Exception, match="beam_static_tolerance"):
        truncate_beam(full, 4, "yz", 1.5)
