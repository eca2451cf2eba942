"""``spreadsim rheology --slump-flow D``: yield stress of fresh concrete from a slump-flow test."""

from __future__ import annotations

import argparse
import json
import math

from spreadsim.scenario import ScenarioError

#: Spread diameters [m] the slump-flow test measures: from the cone's own 200 mm base to
#: beyond the widest self-compacting concrete (~850 mm, EN 206 class SF3).
SLUMP_FLOW_RANGE = (0.2, 1.5)


def run(args: argparse.Namespace) -> int:
    from spreadsim.slosh.rheology import ABRAMS_CONE_VOLUME, yield_stress_from_slump_flow

    d = args.slump_flow
    if not math.isfinite(d) or d <= 0:
        raise ScenarioError("--slump-flow", f"must be a positive diameter (got {d:g})")
    if d > 5.0:  # given in mm
        d = d / 1000.0
    lo, hi = SLUMP_FLOW_RANGE
    if not lo <= d <= hi:
        raise ScenarioError(
            "--slump-flow",
            f"{1000 * d:.4g} mm is outside the slump-flow test's range {1000 * lo:g}-{1000 * hi:g} mm "
            "(EN 12350-8; the spread must be thin against its diameter for Roussel & Coussot's formula)",
        )
    if not math.isfinite(args.density) or not 500.0 <= args.density <= 5000.0:
        raise ScenarioError("--density", f"must be a concrete density in [500, 5000] kg/m^3 (got {args.density:g})")
    volume = ABRAMS_CONE_VOLUME if args.volume is None else args.volume
    if not math.isfinite(volume) or not 1e-4 <= volume <= 0.1:
        raise ScenarioError("--volume", f"must be a sample volume in [1e-4, 0.1] m^3 (got {volume:g})")
    cal = yield_stress_from_slump_flow(d, density=args.density, volume=volume)
    if args.json:
        print(json.dumps(cal.as_dict(), indent=2))
    else:
        print(f"slump flow D = {1000 * d:.0f} mm, rho = {args.density:g} kg/m^3, volume = {1000 * volume:.2f} L")
        print(
            f"yield stress tau0 = {cal.yield_stress:.1f} Pa   (Roussel & Coussot 2005: tau0 = 225 rho g V^2 / (128 pi^2 R^5))"
        )
        print(f"mean final thickness {1000 * cal.mean_thickness:.1f} mm, h/R = {cal.aspect_ratio:.3f}: {cal.note}")
        print(f'use: --set concrete.rheology="bingham" --set concrete.yield_stress={cal.yield_stress:.1f}')
    return 0
