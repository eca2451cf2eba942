"""Slosh modes in the linear models (issue 6: modes classified as slosh): the equivalent
spring-mass slosh modes of potential theory coupled to the hopper."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from spreadsim.analytic.linearize import linearize
from spreadsim.linear.modes import damped_modes, normal_modes
from spreadsim.slosh.equivalent import slosh_modes
from spreadsim.vibration.slosh import SLOSH_PART, with_slosh

from .conftest import CONSERVATIVE, scenario_with


def test_held_pendulum_with_slosh_modes_matches_the_coupled_textbook_system():
    """Trolley locked, sway in X: the hopper pendulum (m g / l) carrying
    slosh oscillators m_n on k_n = m_n w_n^2 (Housner/Graham-Rodriguez equivalent model)
    has the eigenfrequencies of M = [[m, m_n], [m_n, diag m_n]], K = diag(m g/l, k_n)."""
    sc = scenario_with(*CONSERVATIVE, "vibration.slosh_modes=2")
    base = linearize("rigid5", sc, drive_condition="locked")
    system = with_slosh(base, sc, 2)
    geo = sc.machine.hopper.geometry
    g, l, m = sc.environment.gravity, sc.machine.hopper.length, sc.machine.hopper.mass
    modes = slosh_modes(geo.width, geo.depth, geo.fill_height, sc.concrete.density, 2, 0.0, "x")
    mn = np.array([md.mass for md in modes])
    wn = np.array([md.omega(g, geo.fill_height) for md in modes])
    M = np.zeros((3, 3))
    M[0, 0] = m
    M[0, 1:] = M[1:, 0] = mn
    M[1:, 1:] = np.diag(mn)
    K = np.diag(np.r_[m * g / l, mn * wn**2])
    expected = np.sqrt(sla.eigh(K, M, eigvals_only=True)) / (2 * np.pi)
    f = normal_modes(system).frequencies_hz
    for target in expected:
        assert f[np.argmin(np.abs(f - target))] == pytest.approx(target, rel=1e-6)
    # the slosh modes are there and labelled; the rigid-concrete sway X is gone
    labels = damped_modes(system).labels
    assert labels.count("slosh") >= 2
    assert system.coordinates[-4:] == ("slosh_x1", "slosh_x3", "slosh_y1", "slosh_y3")


def test_slosh_parts_and_effective_masses():
    """Parts still sum to M, K, C; the total moving mass (effective-mass sums) is
    unchanged, since a rigid translation leaves the concrete at rest in the hopper; the
    first slosh mode's kinetic energy is mostly in the sloshing concrete."""
    sc = scenario_with("vibration.slosh_modes=1")
    base = linearize("flex7", sc)
    system = with_slosh(base, sc, 1)
    for parts, whole in (
        (system.mass_parts, system.M),
        (system.stiffness_parts, system.K),
        (system.damping_parts, system.C),
    ):
        assert np.abs(sum(parts.values()) - whole).max() <= 1e-10 * np.abs(whole).max()
    before = normal_modes(base).effective_mass
    after = normal_modes(system).effective_mass
    for d in before:
        assert after[d].sum() == pytest.approx(before[d].sum(), rel=1e-9)
    from spreadsim.vibration.energy import modal_energy

    modes = damped_modes(system)
    names, kinetic = modal_energy(system, modes)["kinetic"]
    k = next(i for i in modes.oscillatory if modes.labels[i] == "slosh")
    assert kinetic[k, names.index(SLOSH_PART)] / kinetic[k].sum() > 0.5
    # the output is the oscillators' force on the hopper: spring plus damper
    row = system.outputs.index("slosh_force_x")
    i = system.coordinates.index("slosh_x1")
    assert system.Cd[row, i] > 0 and system.Cv[row, i] > 0


def test_too_much_sloshing_mass_is_refused():
    sc = scenario_with("machine.hopper.mass=3000.0")
    with pytest.raises(ValueError, match="exceeds the hopper mass"):
        with_slosh(linearize("rigid5", sc), sc, 1)
