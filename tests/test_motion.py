"""Input shapers and the shaped move against closed forms nobody here wrote: the
residual vibration of a linear oscillator after a ZV / ZVD-shaped move is
|cos(pi f / (2 f_d))| / cos^2(pi f / (2 f_d)) of the unshaped one (Singer & Seering
1990), the EI shaper keeps it below its tolerance over +-20 % (Singhose, Seering &
Singer 1994); measured by integrating the oscillator under the shaped acceleration."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from spreadsim.motion import shaped_move, trapezoid
from spreadsim.motion.shapers import UNSHAPED, convolve, ei, residual_ratio, zv, zvd

MOVE = (4.0, 0.4, 0.4)  # distance [m], v_max [m/s], a_max [m/s^2]: the paper's trolley move


def _residual(shaper, f: float, zeta: float = 0.0) -> float:
    """Residual amplitude of x'' + 2 z w x' + w^2 x = -a(t) after the shaped move, at the
    end of the move (x, x' at rest before it)."""
    times, amps = shaper.arrays()
    w = 2.0 * math.pi * f

    def rhs(t, y):
        a = shaped_move(t, *MOVE, times, amps)[2]
        return [y[1], -a - 2.0 * zeta * w * y[1] - w * w * y[0]]

    t_a = MOVE[1] / MOVE[2]
    end = 2 * t_a + (MOVE[0] - MOVE[1] ** 2 / MOVE[2]) / MOVE[1] + shaper.duration
    breaks = sorted(
        {0.0, end}
        | {t + c for t in shaper.times for c in (0.0, t_a, end - shaper.duration - t_a, end - shaper.duration)}
    )
    y = np.zeros(2)
    for lo, hi in zip(breaks, breaks[1:]):
        if hi > lo:
            y = solve_ivp(rhs, (lo, hi), y, rtol=1e-11, atol=1e-13, method="DOP853").y[:, -1]
    wd = w * math.sqrt(1.0 - zeta**2)
    return math.hypot(y[0], (y[1] + zeta * w * y[0]) / wd)


@pytest.mark.parametrize("ratio", [0.6, 0.8, 1.0, 1.25, 1.4])
def test_zv_and_zvd_residuals_follow_singer_and_seering(ratio):
    f_d = 0.45  # the paper hopper's sway
    f = ratio * f_d
    plain = _residual(UNSHAPED, f)
    c = abs(math.cos(math.pi * ratio / 2.0))
    assert _residual(zv(f_d), f) == pytest.approx(c * plain, abs=1e-6 * plain)
    assert _residual(zvd(f_d), f) == pytest.approx(c * c * plain, abs=1e-6 * plain)


def test_the_ei_shaper_stays_within_its_tolerance_over_its_band():
    f_d = 0.45
    for zeta in (0.0, 0.02):
        s = ei(f_d, zeta)
        for ratio in (0.82, 0.9, 1.0, 1.1, 1.18):
            f = ratio * f_d
            measured = _residual(s, f, zeta) / _residual(UNSHAPED, f, zeta)  # each at the end of its move
            assert measured <= 0.05 + 1e-3, (zeta, ratio, measured)
            assert measured == pytest.approx(float(residual_ratio(s, f, zeta)), abs=1e-5)
    assert residual_ratio(ei(f_d), 1.3 * f_d) > 0.05  # the band ends about +-20 %


def test_a_damped_zv_cancels_its_damped_mode():
    f_d, zeta = 0.45, 0.05
    assert _residual(zv(f_d, zeta), f_d, zeta) < 1e-6 * _residual(UNSHAPED, f_d, zeta)


def test_the_shaped_move_keeps_the_distance_and_lasts_the_shaper_longer():
    s = convolve(zvd(0.45), zv(0.62))
    times, amps = s.arrays()
    assert sum(amps) == pytest.approx(1.0)
    t_a = MOVE[1] / MOVE[2]
    plain_end = 2 * t_a + (MOVE[0] - MOVE[1] ** 2 / MOVE[2]) / MOVE[1]
    pos, vel, acc = shaped_move(plain_end + s.duration + 1e-9, *MOVE, times, amps)
    assert pos == pytest.approx(MOVE[0]) and vel == pytest.approx(0.0, abs=1e-12) and acc == 0.0
    assert shaped_move(plain_end + s.duration - 0.05, *MOVE, times, amps)[1] > 0.0
    peak = max(abs(shaped_move(t, *MOVE, times, amps)[1]) for t in np.linspace(0, plain_end + s.duration, 2001))
    assert peak <= MOVE[1] + 1e-12  # the shaped command never exceeds the speed limit
    u_t, u_a = UNSHAPED.arrays()
    for t in (0.3, 1.0, 5.0, 10.5):
        assert shaped_move(t, *MOVE, u_t, u_a) == trapezoid(t, *MOVE)


@pytest.mark.heavy
def test_shaped_moves_leave_the_paper_hopper_still_on_flex7_and_the_multibody_model(tmp_path):
    """The paper's 4 m trolley move: the trapezoid leaves the hopper swinging by 0.14 rad;
    a ZV shaper designed on the linear model's sway mode cuts the residual below 5 % at
    1.1 times the move time (flex7) and below 10 % on the multibody model; ZVD, also
    insensitive to the frequency's error, below 1 %."""
    from spreadsim.machine.move_plan import plan_moves
    from spreadsim.scenario import load_scenario

    rows = {
        r.name: r.row
        for r in plan_moves(
            load_scenario(None, ['multibody.beams="rigid"']), "x", checks=("flex7", "multibody"), folder=tmp_path
        )
    }
    assert rows["trapezoid"]["flex7_residual_sway_rad"] == pytest.approx(0.14, abs=0.01)
    zv_row, zvd_row, ei_row = rows["zv"], rows["zvd"], rows["ei"]
    assert zv_row["move_time_vs_trapezoid"] <= 1.25 and zv_row["flex7_residual_sway_vs_trapezoid"] < 0.05
    assert zv_row["multibody_residual_sway_rad"] < 0.10 * rows["trapezoid"]["multibody_residual_sway_rad"]
    assert zvd_row["flex7_residual_sway_vs_trapezoid"] < 0.01
    assert ei_row["flex7_residual_sway_vs_trapezoid"] < 0.055  # its design tolerance, 5 %


def test_the_slosh_stage_follows_the_shaped_move():
    from spreadsim.slosh.loading import trapezoid_acceleration

    table = trapezoid_acceleration(*MOVE, 0.5, 20.0, zvd(0.45))
    t, a = table[:, 0], table[:, 1]
    v = np.concatenate([[0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * np.diff(t))])
    assert abs(v[-1]) < 1e-12 and np.trapezoid(v, t) == pytest.approx(MOVE[0], rel=1e-4)
    assert np.abs(a).max() <= MOVE[2] + 1e-12


def test_plan_command_writes_profiles_figures_and_summary(tmp_path, capsys):
    import json

    from spreadsim.cli import main

    out = tmp_path / "plan"
    assert main(["plan", "paper", "-o", str(out), "--profiles", "trapezoid,zv"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert [r["profile"] for r in summary["profiles"]] == ["trapezoid", "zv"]
    header = (out / "profiles.csv").read_text().splitlines()[0]
    assert "move_time_s" in header and "flex7_residual_sway_rad" in header
    for name in ("moves.png", "sensitivity.png", "fill.png"):
        assert (out / name).stat().st_size > 10_000
    assert main(["plan", "paper", "-o", str(tmp_path / "bad"), "--profiles", "zz"]) == 2
    assert "--profiles" in capsys.readouterr().err


def test_the_jerk_limited_move_ramps_its_acceleration_at_j_max_and_keeps_the_distance():
    from spreadsim.motion.profile import jerk_limited

    t = np.linspace(0.0, 12.5, 62501)
    j_max = 0.8
    s, v, a = np.array([jerk_limited(x, *MOVE, MOVE[2] / j_max) for x in t]).T
    assert s[-1] == pytest.approx(MOVE[0]) and v[-1] == pytest.approx(0.0, abs=1e-12)
    assert np.abs(a).max() == pytest.approx(MOVE[2], rel=1e-9)
    assert np.abs(np.diff(a) / np.diff(t)).max() == pytest.approx(j_max, rel=1e-6)
    assert np.abs(np.gradient(s, t) - v).max() < 1e-6 and np.abs(np.gradient(v, t) - a).max() < 1e-3


@pytest.mark.heavy
def test_the_optimal_shaper_is_the_shortest_that_keeps_its_band():
    """Zero vibration at the design mode, at most the tolerance over the band, shorter
    than ZVD and EI where they are more robust than needed; the band of a single
    frequency gives the ZV shaper (Singer & Seering's shortest zero-vibration shaper)."""
    from spreadsim.motion.shapers import optimal

    f, zeta = 0.447, 0.0074
    assert optimal(f, zeta).duration == pytest.approx(zv(f, zeta).duration, rel=1e-6)
    for band in ((0.42, 0.48), (0.40, 0.50)):
        s = optimal(f, zeta, band, tolerance=0.05)
        assert float(residual_ratio(s, f, zeta)) < 1e-5
        assert residual_ratio(s, np.linspace(*band, 101), zeta).max() <= 0.05 + 1e-3
        assert s.duration < zvd(f, zeta).duration and s.duration < ei(f, zeta).duration
        assert all(a >= 0 for a in s.amplitudes) and sum(s.amplitudes) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="no shaper"):
        optimal(f, zeta, (0.05, 4.0), tolerance=0.01, max_impulses=3)


def test_plan_rows_name_the_profile_and_its_peak_jerk():
    from spreadsim.machine.move_plan import plan_moves
    from spreadsim.scenario import load_scenario

    rows = [r.row for r in plan_moves(load_scenario(None, ["drive.x.j_max=0.8"]), "x", ("trapezoid", "zv"), ("flex7",))]
    assert [r["name"] for r in rows] == ["trapezoid", "zv"]
    assert rows[0]["peak_jerk_m_s3"] == pytest.approx(0.8, rel=1e-6)  # the S-curve's ramps
    from spreadsim.lagrange.simulation import drive_shapers

    first = max(drive_shapers(load_scenario(None, ["drive.x.j_max=0.8", "drive.x.shaper='zv'"]))["x"].amplitudes)
    assert rows[1]["peak_jerk_m_s3"] == pytest.approx(first * 0.8, rel=1e-3)  # the two impulses' ramps do not overlap
    assert rows[1]["residual_sway_rad"] < 0.05 * rows[0]["residual_sway_rad"]
    assert rows[1]["move_time_s"] == pytest.approx(
        rows[0]["move_time_s"] + 0.5 / 0.4474, rel=1e-2
    )  # + half a sway period
    plain = plan_moves(load_scenario(None), "x", ("trapezoid",), ("flex7",))[0].row
    assert plain["peak_jerk_m_s3"] is None


def test_plan_of_one_axis_times_that_axis_move_while_the_other_moves():
    """The cart's Y trapezoid (1 m at 0.5 m/s, 0.25 m/s²: d/v + v/a = 4 s) is timed on its
    own, not by the end of the paper's longer X move (11 s)."""
    from spreadsim.machine.move_plan import plan_moves
    from spreadsim.scenario import load_scenario

    values = ["drive.y.mode='velocity'", "drive.y.distance=1.0", "drive.y.v_max=0.5", "drive.y.a_max=0.25"]
    row = plan_moves(load_scenario(None, values), "y", ("trapezoid",), ("flex7",))[0].row
    assert row["move_time_s"] == pytest.approx(1.0 / 0.5 + 0.5 / 0.25, rel=1e-12)
