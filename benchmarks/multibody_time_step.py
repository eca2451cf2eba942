"""Convergence of the multibody model in its time step: the table behind ``multibody.time_step``.

    python benchmarks/multibody_time_step.py --modal-file beam_modal.npz [--steps 0.5 1 2 5 10 20] [--t-end 20]

Runs the paper scenario's move (``--t-end`` simulated seconds, flexible beams on the kept
basis, the modal superelement formulation) at each fixed generalized-alpha step
(milliseconds) and prints, against the finest step (results sampled every ``--output-dt``,
or every step if that is longer): the largest rail deflection, the
peak sway angle, the sway period after the move, the peak rack force of each drive line,
and the real-time factor. The FFRF formulation at the scenario's default step is printed
beside it (the reference of the superelement). Without ``--modal-file`` the beam FE stage
makes a coarse (``--fast``) modal file first.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from spreadsim.fem.beam import beam_modes
from spreadsim.multibody.flexbody import load_flexible_beam, truncate_beam
from spreadsim.multibody.simulate import simulate_multibody
from spreadsim.scenario import load_scenario
from spreadsim.stages.fem import write_beam_outputs


def sway_period(t: np.ndarray, theta: np.ndarray, after: float) -> float:
    """Mean period [s] of the sway from its zero crossings (linear interpolation) after ``after``."""
    keep = t > after
    t, theta = t[keep], theta[keep]
    i = np.flatnonzero(np.sign(theta[:-1]) * np.sign(theta[1:]) < 0)
    crossings = t[i] - theta[i] * (t[i + 1] - t[i]) / (theta[i + 1] - theta[i])
    return float(2.0 * np.mean(np.diff(crossings))) if len(crossings) > 2 else float("nan")


def metrics(overrides: list[str], flex: list, move_end: float) -> dict[str, float]:
    """Key results of one run of the paper move with ``overrides``."""
    scenario = load_scenario(None, overrides)
    result = simulate_multibody(scenario, flex)
    s, ds = result.summary, result.dataset
    rack = s["max_rack_force_N"]
    return {
        "deflection_mm": 1e3 * s["max_beam_deflection_m"],
        "sway_mrad": 1e3 * s["peak_theta_x_rad"],
        "period_s": sway_period(ds["t"].values, ds["theta_x"].values, move_end),
        "rack_trolley_N": rack.get("trolley", float("nan")),
        "rack_cart_N": max((v for k, v in rack.items() if k.startswith("cart")), default=float("nan")),
        "rtf": s["real_time_factor"],
        "wall_s": s["t_end_s"] / s["real_time_factor"],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--modal-file", default="")
    ap.add_argument("--steps", type=float, nargs="+", default=[0.5, 1.0, 2.0, 5.0, 10.0, 20.0], help="time steps [ms]")
    ap.add_argument("--t-end", type=float, default=20.0, help="simulated time [s]")
    ap.add_argument(
        "--output-dt",
        type=float,
        default=0.001,
        help="sampling of the results [s]: fine enough for the peaks of the rack force's mesh oscillation",
    )
    args = ap.parse_args()
    base = [f"simulation.t_end={args.t_end}", f"simulation.output_dt={args.output_dt}"]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(args.modal_file) if args.modal_file else None
        if path is None:
            scenario = load_scenario(None)
            write_beam_outputs(beam_modes(scenario, fast=True), Path(tmp), plots=False)
            path = Path(tmp) / "beam_modal.npz"
        scenario = load_scenario(None)
        mb = scenario.multibody
        fb = truncate_beam(load_flexible_beam(path), mb.beam_modes, mb.beam_static_correction, mb.beam_static_tolerance)
        d = scenario.drive.x
        move_end = d.start_time + d.distance / d.v_max + d.v_max / d.a_max + 1.0  # the move and a second of settling
        rows = {}
        for step in sorted(args.steps):
            start = time.perf_counter()
            rows[step] = metrics(
                base + [f"multibody.time_step={step / 1e3}", "multibody.beam_formulation=modal"], [fb, fb], move_end
            )
            print(f"  {step:g} ms done in {time.perf_counter() - start:.1f} s", flush=True)
        ref_step = min(rows)
        ref = rows[ref_step]
        keys = tuple(
            k
            for k in ("deflection_mm", "sway_mrad", "period_s", "rack_trolley_N", "rack_cart_N")
            if np.isfinite(ref[k])
        )
        print(
            f"\nmodal superelement beams, {fb.n_q} coordinates per beam, {args.t_end:g} s of the paper move; "
            f"differences against {ref_step:g} ms in %\n"
        )
        heads = {
            "deflection_mm": "rail deflection [mm]",
            "sway_mrad": "peak sway [mrad]",
            "period_s": "sway period [s]",
            "rack_trolley_N": "trolley rack force [N]",
            "rack_cart_N": "cart rack force [N]",
        }
        print("| step [ms] | " + " | ".join(heads[k] for k in keys) + " | real-time factor |")
        print("|---" * (len(keys) + 2) + "|")
        for step, row in rows.items():
            cells = [
                f"{row[k]:.5g} ({100 * (row[k] - ref[k]) / ref[k]:+.3f} %)" if step != ref_step else f"{row[k]:.5g}"
                for k in keys
            ]
            print(f"| {step:g} | " + " | ".join(cells) + f" | {row['rtf']:.2f} |")
        default = mb.time_step
        ffrf = metrics(base + [f"multibody.time_step={default}", "multibody.beam_formulation=ffrf"], [fb, fb], move_end)
        modal = rows.get(1e3 * default) or metrics(base + [f"multibody.time_step={default}"], [fb, fb], move_end)
        print(
            f"\nFFRF beams at the default step {1e3 * default:g} ms: "
            + ", ".join(f"{k} {ffrf[k]:.6g} (modal {100 * (modal[k] - ffrf[k]) / ffrf[k]:+.2e} %)" for k in keys)
            + f"; real-time factor {ffrf['rtf']:.2f} against {modal['rtf']:.2f} ({modal['rtf'] / ffrf['rtf']:.1f}x)"
        )


if __name__ == "__main__":
    main()
