"""Benchmark: real-time factor of the multibody model and what a step costs, per part.

    python benchmarks/bench_multibody.py [--t-end 10] [--modal-file beam_modal.npz] [--twoway-t 2]

Runs the paper scenario's 4 m move (``--t-end`` simulated seconds) with

* rigid beams, no slosh (the rigid5-equivalent model),
* two flexible beams on the modal file's whole Craig-Bampton basis, and on the
  scenario's kept basis (``multibody.beam_modes`` modes + static correction; the model the
  CLI runs) — wheels on the moving rail markers, servo drive lines — as modal superelements
  (the default) and as FFRF bodies (``multibody.beam_formulation = "ffrf"``, the reference),
* the same with one-way equivalent-slosh loads (the full model of the issue),
* two-way co-simulation with the equivalent slosh model (``--twoway-t`` seconds),
* two-way with the slosh model's modes as bodies in the model (``--t-end`` seconds),

and prints the real-time factor (simulated / wall time) of each, the share of the
Python pre-step work (moving the rail markers, drive set points, loads) in the flexible
run, the number of coordinates, Newton iterations, and the cost per flexible beam. Without
``--modal-file`` the beam FE stage makes a coarse (``--fast``) modal file first.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from spreadsim.cosim.master import cosimulate
from spreadsim.fem.beam import beam_modes
from spreadsim.machine.routes import rom_force_table
from spreadsim.multibody.flexbody import load_flexible_beam, truncate_beam
from spreadsim.multibody.simulate import table_force
from spreadsim.multibody.subsystem import MultibodySubsystem
from spreadsim.scenario import load_scenario
from spreadsim.slosh.equivalent import EquivalentSloshModel
from spreadsim.stages.fem import write_beam_outputs


def _timed_run(scenario, flex, hopper_force=None) -> tuple[float, float, MultibodySubsystem]:
    sub = MultibodySubsystem(scenario, flex, hopper_force)
    sub.init()
    pre = sub._pre_step
    spent = [0.0]

    def timed(mbs, t):
        start = time.perf_counter()
        out = pre(mbs, t)
        spent[0] += time.perf_counter() - start
        return out

    sub.model.mbs.SetPreStepUserFunction(timed)
    sub.step(scenario.simulation.t_end)
    return sub.wall_time, spent[0], sub


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--modal-file", default="")
    ap.add_argument("--twoway-t", type=float, default=2.0)
    ap.add_argument(
        "--ffrf-step",
        type=float,
        default=0.002,
        help="time step of the FFRF reference run [s] (the default before the superelement)",
    )
    args = ap.parse_args()
    base = load_scenario(None, [f"simulation.t_end={args.t_end}", "simulation.output_dt=0.01"])
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(args.modal_file) if args.modal_file else None
        if path is None:
            start = time.perf_counter()
            result = beam_modes(base, fast=True)
            write_beam_outputs(result, Path(tmp), plots=False)
            path = Path(tmp) / "beam_modal.npz"
            print(f"modal file (FE stage, --fast mesh): {time.perf_counter() - start:.1f} s")
        full_beam = load_flexible_beam(path)
        mb = base.multibody
        fb = truncate_beam(full_beam, mb.beam_modes, mb.beam_static_correction, mb.beam_static_tolerance)
        flex = [fb, fb]
        print(
            f"flexible beam: {fb.nodes.shape[0]} vertices, {full_beam.n_q} Craig-Bampton coordinates, "
            f"{fb.n_q} kept ({mb.beam_modes} modes + static correction '{mb.beam_static_correction}' to {mb.beam_static_tolerance:g})"
        )

        rigid = base.model_copy(update={"multibody": base.multibody.model_copy(update={"beams": "rigid"})})
        warm = MultibodySubsystem(
            rigid, None
        )  # loads the compiled move profile and servo law once, outside the timings
        warm.init()
        warm.step(0.1)
        wall, pre, sub = _timed_run(rigid, None)
        print(
            f"rigid beams, no slosh:        RTF {args.t_end / wall:7.2f}  "
            f"({sub.model.mbs.systemData.ODE2Size()} ODE2 coordinates, {wall:.2f} s)"
        )
        wall_r = wall

        wall, pre, sub = _timed_run(base, [full_beam, full_beam])
        print(
            f"flexible beams, full basis:   RTF {args.t_end / wall:7.2f}  "
            f"({sub.model.mbs.systemData.ODE2Size()} ODE2 coordinates, {wall:.2f} s)"
        )
        wall_full = wall

        ffrf = base.model_copy(
            update={
                "multibody": base.multibody.model_copy(update={"beam_formulation": "ffrf", "time_step": args.ffrf_step})
            }
        )
        wall_ffrf, pre, sub = _timed_run(ffrf, flex)
        print(
            f"flexible FFRF beams (reference, {1e3 * args.ffrf_step:g} ms steps), kept basis: "
            f"RTF {args.t_end / wall_ffrf:7.2f}  ({wall_ffrf:.2f} s)"
        )
        wall, pre, sub = _timed_run(base, flex)
        print(f"  kept basis vs full basis:   {wall_full / wall:.2f}x faster")
        n_flex = sub.model.mbs.systemData.ODE2Size()
        print(
            f"flexible beams, no slosh:     RTF {args.t_end / wall:7.2f}  ({n_flex} ODE2 coordinates, {wall:.2f} s; "
            f"Python pre-step {100 * pre / wall:.1f} %; "
            f"{wall_ffrf / wall:.1f}x the FFRF beams)"
        )
        print(f"  cost per flexible beam:     {(wall - wall_r) / 2 / args.t_end:.3f} s per simulated s")
        free = sub.collect()
        table = rom_force_table(base, free)
        wall, pre, sub = _timed_run(base, flex, table_force(table))
        print(
            f"flexible + one-way slosh ROM: RTF {args.t_end / wall:7.2f}  ({wall:.2f} s; Python pre-step {100 * pre / wall:.1f} %)"
        )

        short = base.model_copy(update={"simulation": base.simulation.model_copy(update={"t_end": args.twoway_t})})
        sub = MultibodySubsystem(short, flex)
        sub.init()
        slosh = EquivalentSloshModel.from_scenario(short)
        start = time.perf_counter()
        mb = short.multibody
        log = cosimulate(
            sub,
            slosh,
            args.twoway_t,
            macro_step=mb.coupling_dt,
            tolerance=mb.coupling_tolerance,
            max_iterations=mb.coupling_max_iterations,
            concrete_mass=slosh.mass,
            gravity=short.environment.gravity,
        )
        wall = time.perf_counter() - start
        its = sum(log.iterations) / len(log.iterations)
        print(
            f"flexible + two-way slosh ROM: RTF {args.twoway_t / wall:7.3f}  ({wall:.1f} s for {args.twoway_t:g} s; "
            f"{its:.2f} passes per {mb.coupling_dt:g} s macro-step, "
            f"max coupling error {max(log.error):.2e}; slosh model {100 * log.wall_slosh / wall:.2f} %)"
        )
        cosim_rtf = args.twoway_t / wall
        bodies = MultibodySubsystem(base, flex, slosh=EquivalentSloshModel.from_scenario(base))
        bodies.init()
        bodies.step(args.t_end)
        rtf = args.t_end / bodies.wall_time
        print(
            f"flexible + two-way slosh modes as bodies in the model (the full model): RTF {rtf:7.3f}  "
            f"({bodies.wall_time:.2f} s for {args.t_end:g} s; "
            f"{rtf / cosim_rtf:.1f}x the co-simulation above)"
        )
        print(
            f"yardstick: spreadsim.simulate('rigid5') of the paper scenario, 20 s simulated: {_rigid5_ms():.2f} ms "
            "(the compiled kernel alone: benchmarks/bench_models.py)"
        )


def _rigid5_ms() -> float:
    from spreadsim.lagrange.simulation import simulate

    scenario = load_scenario(None)
    simulate("rigid5", scenario)  # compile / load the kernel
    best = float("inf")
    for _ in range(5):
        start = time.perf_counter()
        simulate("rigid5", scenario)
        best = min(best, time.perf_counter() - start)
    return 1e3 * best


if __name__ == "__main__":
    main()
