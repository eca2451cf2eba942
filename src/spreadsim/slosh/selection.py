"""Which equivalent slosh model a run couples to the hopper: one rule for every stage.

:func:`select_slosh_model` decides between a CFD calibration (``slosh_model.json`` of
:mod:`spreadsim.slosh.calibrate`), "the concrete moves with the hopper" (no slosh modes)
and potential theory with a damping ratio valid for the scenario's concrete:

1. **A calibration file** is used when it is acceptable (``acceptable``) and was made on
   this hopper (width, mean fill depth, density, gravity) with this concrete (rheology,
   kinematic viscosity, yield stress, flow index) and wall condition. A calibration whose
   regime is ``"rigid"`` gives no model (None): the concrete rides with the hopper.
   A file the user gave (``explicit``, e.g. ``--slosh-model``) that cannot be read, is not
   acceptable or belongs to another hopper or concrete is an error
   (:class:`SloshModelError`), never replaced. A file of the chain's slosh stage that is
   not usable is replaced by the model of step 2, and the reason says why.
2. **Without a usable calibration** the model is built for the scenario's concrete:

   * a yield-stress concrete (``concrete.yield_stress > 0``) that its yield stress holds
     against the largest wave the machine's move could raise
     (:func:`spreadsim.slosh.damping.yield_check`: ``tau_0 >= rho g h k_1 A``) moves with
     the hopper (None); one that yields is refused: its damping depends on the wave's
     amplitude and no linear estimate is made;
   * the paper concrete in the paper hopper (Newtonian 20 Pa s, 2400 kg/m^3, rectangular
     section 1.6 m wide filled to 0.6 m, no-slip walls), or any concrete when
     ``slosh.rom_damping_ratio`` is set to a value of its own: potential theory with
     ``slosh.rom_damping_ratio`` (the default 0.056 was fitted to that case's CFD);
   * another Newtonian concrete: potential theory with the laminar boundary-layer damping
     of every mode (:func:`spreadsim.slosh.damping.laminar_damping`, Case & Parkinson
     1957, Keulegan 1959), refused when its Stokes layer is too thick for the thin-layer
     theory (very viscous concrete near or past critical damping: only a CFD calibration
     measures it); a power-law (Herschel-Bulkley, n != 1) concrete is refused.

``docs/slosh.md`` (*Choosing the slosh model*) has the rule with the numbers.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from spreadsim.errors import InputFileError, SpreadsimError
from spreadsim.scenario import Scenario, Slosh

from .damping import laminar_damping, mode1_response_amplitude, yield_check
from .equivalent import EquivalentSloshModel
from .mesh import HopperSection
from .slosh_model import CalibratedSloshModel

__all__ = [
    "select_slosh_model",
    "SloshModelError",
    "PAPER_FIT",
    "PaperFit",
    "SOURCE_CALIBRATION",
    "SOURCE_RIGID",
    "SOURCE_FITTED",
    "SOURCE_SET",
    "SOURCE_LAMINAR",
    "NO_CALIBRATION",
]

#: ``source`` of a model calibrated on a CFD run
SOURCE_CALIBRATION = "CFD calibration"
#: ... of no model: the concrete moves with the hopper (no slosh modes)
SOURCE_RIGID = "moves with the hopper"
#: ... of potential theory with slosh.rom_damping_ratio for the concrete and hopper it was fitted to
SOURCE_FITTED = "potential theory, damping slosh.rom_damping_ratio"
#: ... of potential theory with a slosh.rom_damping_ratio set in the scenario
SOURCE_SET = "potential theory, damping slosh.rom_damping_ratio as set in the scenario"
#: ... of potential theory with the laminar boundary-layer damping of the scenario's concrete
SOURCE_LAMINAR = "potential theory, laminar boundary-layer damping"


#: the start of ``reason`` when no calibration file is given (every consumer says the same)
NO_CALIBRATION = "no calibrated slosh model (the slosh stage did not run)"


class SloshModelError(SpreadsimError):
    """No slosh model can be chosen: a given file is unusable, or there is no damping valid for
    the concrete (one line naming the file or the concrete and why)."""


@dataclass(frozen=True)
class PaperFit:
    """The case the default ``slosh.rom_damping_ratio`` was fitted to: ``spreadsim slosh paper``
    (120 x 80 cells, first mode of the CFD), docs/slosh.md."""

    rheology: str = "newtonian"
    viscosity_pa_s: float = 20.0
    density_kg_m3: float = 2400.0
    shape: str = "rectangular"
    width_m: float = 1.6
    fill_height_m: float = 0.6  #: mean fill depth
    wall: str = "no_slip"

    def differences(self, scenario: Scenario, fill_height: float) -> list[str]:
        """What of ``scenario`` (mean fill depth ``fill_height``) differs from the fitted case (empty: nothing)."""
        c, geo = scenario.concrete, scenario.machine.hopper.geometry
        out = []
        if c.rheology != self.rheology:
            out.append(f"concrete.rheology = {c.rheology!r}")
        for key, mine, fitted in (
            ("concrete.viscosity", c.viscosity, self.viscosity_pa_s),
            ("concrete.density", c.density, self.density_kg_m3),
            ("machine.hopper.geometry.width", geo.width, self.width_m),
            ("mean fill depth", fill_height, self.fill_height_m),
        ):
            if abs(mine - fitted) > 1e-3 * fitted:
                out.append(f"{key} = {mine:g}")
        if geo.shape != self.shape:
            out.append(f"machine.hopper.geometry.shape = {geo.shape!r}")
        if scenario.slosh.wall != self.wall:
            out.append(f"slosh.wall = {scenario.slosh.wall!r}")
        return out


#: The paper case behind the default ``slosh.rom_damping_ratio``.
PAPER_FIT = PaperFit()


def select_slosh_model(
    scenario: Scenario,
    calibration_path: str | Path | CalibratedSloshModel | None = None,
    *,
    explicit: bool = False,
    axes: str = "x",
    n_modes: int | None = None,
) -> tuple[EquivalentSloshModel | None, dict[str, Any]]:
    """The equivalent slosh model of the scenario's hopper and concrete, and where it came from.

    Parameters
    ----------
    scenario
        Hopper geometry and fill, concrete, gravity, ``slosh.rom_modes``,
        ``slosh.rom_damping_ratio``, ``slosh.wall`` and the drives (their move is the
        loading of the yield criterion).
    calibration_path
        A ``slosh_model.json`` (format ``spreadsim slosh model v1``), a calibration already
        read from one, or None.
    explicit
        True when the user named the file (``--slosh-model``): then an unusable file is an
        error. False for the artifact of the chain's slosh stage: an unusable one is replaced
        by the model for this concrete, the reason says why.
    axes
        Horizontal axes that slosh: ``"x"``, ``"y"`` or ``"xy"`` (as
        :class:`~spreadsim.slosh.equivalent.EquivalentSloshModel`).
    n_modes
        Modes per axis; None: ``slosh.rom_modes``.

    Returns
    -------
    model : EquivalentSloshModel or None
        None when the concrete moves with the hopper (no slosh modes: it rides rigidly in
        the hopper mass).
    source : dict
        ``{"source": ..., "reason": ..., "file": ...}``: ``source`` one of
        :data:`SOURCE_CALIBRATION`, :data:`SOURCE_RIGID`, :data:`SOURCE_FITTED`,
        :data:`SOURCE_SET`, :data:`SOURCE_LAMINAR`; ``reason`` the criterion and its numbers
        (and why a chain calibration was not used; without a file it starts with
        :data:`NO_CALIBRATION`), None for a plain oscillating calibration; ``file`` the
        calibration the model came from (None otherwise).

    Raises
    ------
    SloshModelError
        An ``explicit`` file that cannot be read, is not acceptable or belongs to another
        hopper or concrete; any file that cannot be read; no damping valid for this
        concrete (a yield-stress concrete that yields, a power-law concrete, a Newtonian
        one too viscous for the boundary-layer estimate) without a usable calibration.
    ValueError
        ``axes`` or ``n_modes`` out of range.

    Examples
    --------
    >>> from spreadsim.scenario import load_scenario
    >>> model, source = select_slosh_model(load_scenario(None, ["concrete.viscosity=200"]))
    >>> source["source"], round(model.modes[0].damping_ratio, 3)
    ('potential theory, laminar boundary-layer damping', 0.277)
    >>> select_slosh_model(load_scenario(None))[1]["source"]
    'potential theory, damping slosh.rom_damping_ratio'
    """
    if axes not in ("x", "y", "xy"):
        raise ValueError("axes must be 'x', 'y' or 'xy'")
    n = n_modes if n_modes is not None else scenario.slosh.rom_modes
    if n < 1:
        raise ValueError("n_modes must be >= 1")
    if calibration_path is None:
        model, info = _for_this_concrete(scenario, axes, n)
        info["reason"] = NO_CALIBRATION + (f"; {info['reason']}" if info.get("reason") else "")
        return model, info
    if isinstance(calibration_path, CalibratedSloshModel):
        cal, path = calibration_path, Path("(the given calibration)")
    else:
        path = Path(calibration_path)
        cal = _read(path)
    problem = _unusable(cal, scenario)
    if problem is None:
        if cal.rides_rigidly:
            return None, {"source": SOURCE_RIGID, "reason": cal.regime_reason, "file": str(path)}
        model = EquivalentSloshModel.from_calibration(cal, scenario, axes=axes, n_modes=n)
        reason = cal.regime_reason if cal.regime == "overdamped" else None
        return model, {"source": SOURCE_CALIBRATION, "reason": reason, "file": str(path)}
    if explicit:
        raise SloshModelError(f"slosh model {path}: {problem}")
    try:
        model, info = _for_this_concrete(scenario, axes, n)
    except SloshModelError as exc:
        raise SloshModelError(f"the slosh stage's calibration {path} is not used ({problem}), and {exc}") from None
    info["reason"] = f"the slosh stage's calibration {path} is not used ({problem}); {info['reason']}"
    return model, info


# --------------------------------------------------------------------------- the calibration file
def _read(path: Path) -> CalibratedSloshModel:
    """The calibration in ``path``; any failure to read it is a :class:`SloshModelError`."""
    try:
        return CalibratedSloshModel.from_json(path)
    except InputFileError as exc:
        raise SloshModelError(str(exc)) from None
    except FileNotFoundError:
        raise SloshModelError(f"slosh model {path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SloshModelError(f"slosh model {path}: cannot be read ({exc})") from None
    except json.JSONDecodeError as exc:
        raise SloshModelError(f"slosh model {path}: not JSON ({exc})") from None
    except (KeyError, TypeError, ValueError) as exc:
        raise SloshModelError(f"slosh model {path}: not a spreadsim slosh model ({exc})") from None


def _unusable(cal: CalibratedSloshModel, scenario: Scenario) -> str | None:
    """Why ``cal`` is not a model of this hopper and concrete (None: it is)."""
    if not cal.acceptable:
        why = cal.reason or "no reason recorded"
        return f"not acceptable: {why}" if cal.calibrated else f"not calibrated: {why}"
    if not (cal.calibrated or cal.rides_rigidly):
        return f"no slosh modes and no regime: {cal.reason or 'no reason recorded'}"
    mine = _hopper(scenario)
    theirs = {
        "hopper width": (cal.width_m, "m"),
        "mean fill depth": (cal.fill_height_m, "m"),
        "concrete density": (cal.density_kg_m3, "kg/m^3"),
        "gravity": (cal.gravity_m_s2, "m/s^2"),
    }
    for key, (v, unit) in theirs.items():
        if not abs(mine[key] - v) <= 1e-3 * abs(mine[key]):
            return f"made for a {key} of {v:g} {unit}, this scenario has {mine[key]:g} {unit}"
    return _other_concrete(cal.source, scenario)


def _other_concrete(src: Any, scenario: Scenario) -> str | None:
    """Why the CFD run of a calibration (its ``source``) had another concrete or wall (None: the same)."""
    c = scenario.concrete
    if not src:
        return "the file does not say which concrete it was made for (no 'source')"
    if "rheology" in src and src["rheology"] != c.rheology:
        return f"made for {src['rheology']} concrete, this scenario's is {c.rheology}"
    nu = c.viscosity / c.density
    nu_cal = src.get("kinematic_viscosity_m2_s")
    if nu_cal is None:
        return "the file does not say which concrete viscosity it was made for"
    if abs(float(nu_cal) - nu) > 1e-3 * nu:
        return (
            f"made for a concrete of kinematic viscosity {float(nu_cal):.4g} m^2/s "
            f"({float(nu_cal) * c.density:.4g} Pa s at this density), this scenario's is {nu:.4g} m^2/s "
            f"({c.viscosity:g} Pa s)"
        )
    tau0 = c.yield_stress if c.rheology != "newtonian" else 0.0
    if "yield_stress_pa" in src and abs(float(src["yield_stress_pa"]) - tau0) > 1e-3 * max(tau0, 1.0):
        return (
            f"made for a yield stress of {float(src['yield_stress_pa']):g} Pa, this scenario's concrete has {tau0:g} Pa"
        )
    n = c.flow_index if c.rheology == "herschel_bulkley" else 1.0
    if "flow_index" in src and abs(float(src["flow_index"]) - n) > 1e-3:
        return f"made for a flow index of {float(src['flow_index']):g}, this scenario's concrete has {n:g}"
    if "wall" in src and src["wall"] != scenario.slosh.wall:
        return f"made with {src['wall']} walls, this scenario has slosh.wall = {scenario.slosh.wall!r}"
    return None


def _hopper(scenario: Scenario) -> dict[str, float]:
    geo = scenario.machine.hopper.geometry
    return {
        "hopper width": float(geo.width),
        "mean fill depth": _mean_fill(scenario),
        "concrete density": float(scenario.concrete.density),
        "gravity": float(scenario.environment.gravity),
    }


def _mean_fill(scenario: Scenario) -> float:
    """Mean fill depth (volume / width), the depth of the equivalent rectangular tank [m]."""
    sec = HopperSection.from_geometry(scenario.machine.hopper.geometry)
    return float(sec.area_below(sec.fill_height) / sec.width)


# --------------------------------------------------------------------------- without a calibration
def _for_this_concrete(scenario: Scenario, axes: str, n: int) -> tuple[EquivalentSloshModel | None, dict[str, Any]]:
    """The model for the scenario's concrete without a CFD calibration (module docstring, step 2)."""
    c = scenario.concrete
    if c.rheology != "newtonian" and c.yield_stress > 0.0:
        return _yield_stress_concrete(scenario, axes)
    if c.rheology == "herschel_bulkley" and abs(c.flow_index - 1.0) > 1e-12:
        raise SloshModelError(
            f"no slosh damping for a power-law concrete (concrete.flow_index = {c.flow_index:g}) without a CFD "
            "calibration: its viscosity depends on the shear rate; calibrate it on the slosh CFD (spreadsim slosh)"
        )
    h = _mean_fill(scenario)
    zeta = scenario.slosh.rom_damping_ratio
    default = float(Slosh.model_fields["rom_damping_ratio"].default)
    if abs(zeta - default) > 1e-12:
        return EquivalentSloshModel.from_scenario(scenario, damping_ratio=zeta, n_modes=n, axes=axes), {
            "source": SOURCE_SET,
            "reason": f"no CFD calibration; slosh.rom_damping_ratio = {zeta:g} as set in the scenario",
            "file": None,
        }
    differs = PAPER_FIT.differences(scenario, h)
    if not differs:
        return EquivalentSloshModel.from_scenario(scenario, n_modes=n, axes=axes), {
            "source": SOURCE_FITTED,
            "reason": (
                f"no CFD calibration; slosh.rom_damping_ratio = {zeta:g}, fitted to the CFD of this concrete "
                "in this hopper (spreadsim slosh paper)"
            ),
            "file": None,
        }
    return _laminar(scenario, axes, n, h, differs)


def _laminar(
    scenario: Scenario, axes: str, n: int, h: float, differs: list[str]
) -> tuple[EquivalentSloshModel, dict[str, Any]]:
    """Potential theory with the laminar boundary-layer damping of the scenario's Newtonian concrete."""
    c, geo, g = scenario.concrete, scenario.machine.hopper.geometry, scenario.environment.gravity
    nu = c.viscosity / c.density
    est = {
        a: laminar_damping(length, breadth, h, nu, g, n, a)
        for a, length, breadth in (("x", geo.width, geo.depth), ("y", geo.depth, geo.width))
        if a in axes
    }
    for e in est.values():
        if not e.valid:
            raise SloshModelError(
                f"no slosh damping for concrete.viscosity = {c.viscosity:g} Pa s without a CFD calibration: "
                f"along {e.axis}, {e.reason}; calibrate the model on the slosh CFD of this concrete (spreadsim slosh)"
            )
    zx = list(est["x"].damping_ratio) if "x" in est else None
    zy = list(est["y"].damping_ratio) if "y" in est else None
    model = EquivalentSloshModel.from_scenario(
        scenario, damping_ratio=zx if zx is not None else zy, n_modes=n, axes=axes, damping_ratio_y=zy
    )
    modes = ", ".join(f"zeta_{e.axis}{o} = {z:.3g}" for e in est.values() for o, z in zip(e.orders, e.damping_ratio))
    return model, {
        "source": SOURCE_LAMINAR,
        "reason": (
            f"no CFD calibration, and slosh.rom_damping_ratio belongs to the paper concrete in the paper hopper "
            f"({', '.join(differs)} here): laminar boundary-layer damping (Keulegan 1959) for nu = {nu:.4g} m^2/s, "
            f"{modes}"
        ),
        "file": None,
    }


def _yield_stress_concrete(scenario: Scenario, axes: str) -> tuple[None, dict[str, Any]]:
    """No model when the yield stress holds the concrete under the move; else refused."""
    c, geo, g = scenario.concrete, scenario.machine.hopper.geometry, scenario.environment.gravity
    h = _mean_fill(scenario)
    lengths = {"x": geo.width, "y": geo.depth}
    waves = [(a, *_move_wave(scenario, a, lengths[a], h)) for a in axes]
    waves = [w for w in waves if w[1] > 0.0]
    if not waves:  # no drive moves the hopper: the paper's relative method, an abrupt stop from slosh.initial_velocity
        u0 = scenario.slosh.initial_velocity
        a0 = axes[0]
        amp = mode1_response_amplitude(lengths[a0], h, g, initial_velocity=u0)
        waves = [(a0, amp, f"an abrupt stop from slosh.initial_velocity = {u0:g} m/s along {a0} (no drive moves)")]
    checks = [yield_check(c.yield_stress, c.density, g, h, lengths[a], amp, what) for a, amp, what in waves]
    worst = max(checks, key=lambda ch: ch.wave_shear_pa)  # the axis nearest to yielding
    if all(ch.holds for ch in checks):
        return None, {"source": SOURCE_RIGID, "reason": f"no CFD calibration; {worst.text()}", "file": None}
    raise SloshModelError(
        f"no slosh model for concrete.yield_stress = {c.yield_stress:g} Pa without a CFD calibration: {worst.text()}, "
        "and the damping of a yielding concrete depends on the wave's amplitude (no linear estimate); "
        "calibrate it on the slosh CFD (spreadsim slosh)"
    )


def _move_wave(scenario: Scenario, axis: str, length: float, h: float) -> tuple[float, str]:
    """Largest mode-1 wall elevation of undamped potential theory under the drive of ``axis`` [m]
    (0 when the drive does not move the hopper), and the move in words. The hopper is taken
    as moving with the trolley or cart (no sway: its sway only lessens the slosh); a move in
    velocity mode is the unshaped trapezoid, a force-mode drive a step of its largest force on
    the trolley and hopper (and cart along Y)."""
    from .loading import trapezoid_acceleration

    d = scenario.drive.x if axis == "x" else scenario.drive.y
    g = scenario.environment.gravity
    if d.mode == "velocity" and d.distance != 0.0:
        t_ramp = d.v_max / d.a_max + (d.a_max / d.j_max if d.j_max > 0 else 0.0)
        t_end = d.start_time + abs(d.distance) / d.v_max + 2.0 * t_ramp + 1.0
        tab = trapezoid_acceleration(d.distance, d.v_max, d.a_max, d.start_time, t_end, None, d.j_max)
        amp = mode1_response_amplitude(length, h, g, acceleration=[(float(r[0]), float(r[1])) for r in tab])
        return amp, f"the drive.{axis} move (a_max = {d.a_max:g} m/s^2, unshaped)"
    if d.mode == "force":
        forces = [abs(d.force)] + [abs(float(r[1])) for r in d.force_table]
        m = scenario.machine
        mass = m.trolley.mass + m.hopper.mass + (m.cart.mass if axis == "y" else 0.0)
        a = max(forces) / mass
        if a <= 0.0:
            return 0.0, ""
        amp = mode1_response_amplitude(length, h, g, acceleration=[(0.0, 0.0), (1e-4, a)])
        return amp, f"a step of the drive.{axis} force {max(forces):g} N on {mass:g} kg"
    return 0.0, ""
