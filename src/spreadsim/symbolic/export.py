"""Export of derived equations: LaTeX for people, JSON for programs."""

from __future__ import annotations

import json

import sympy as sp

from .models import equations

__all__ = ["to_json", "to_latex", "as_dict"]


def as_dict(name: str) -> dict:
    """Equations of model ``name`` as plain data; every expression is a sympify-able string."""
    eom = equations(name)
    model = eom.model
    n = len(model.coordinates)
    return {
        "model": name,
        "form": "mass_matrix * [coordinate second derivatives] = forcing",
        "coordinates": [q.name for q in model.coordinates],
        "speeds": [u.name for u in model.speeds],
        "accelerations": [a.name for a in eom.accelerations],
        "parameters": [p.name for p in model.parameters],
        "inputs": [i.name for i in model.inputs],
        "descriptions": {
            k: v
            for k, v in model.descriptions.items()
            if k in {s.name for s in model.coordinates + model.parameters + model.inputs}
        },
        "mass_matrix": [[sp.sstr(eom.mass_matrix[i, j]) for j in range(n)] for i in range(n)],
        "forcing": [sp.sstr(f) for f in eom.forcing],
        "kinetic_energy": sp.sstr(model.T),
        "potential_energy": sp.sstr(model.V),
        "dissipation_function": sp.sstr(model.D),
    }


def to_json(name: str) -> str:
    return json.dumps(as_dict(name), indent=2)


_LATEX_NAMES = {
    "theta_x": r"\theta_x",
    "theta_y": r"\theta_y",
    "theta_M": r"\theta_M",
    "zeta_b": r"\zeta_b",
    "k_s": "k_s",
    "l_0": "l_0",
    "M_c": "M_c",
}


def to_latex(name: str) -> str:
    """LaTeX document fragment: energies, then one equation of motion per coordinate."""
    eom = equations(name)
    model = eom.model
    names: dict[sp.Symbol, str] = {}
    for q, u, a in zip(model.coordinates, model.speeds, eom.accelerations):
        base = _LATEX_NAMES.get(q.name, q.name)
        names[q], names[u], names[a] = base, rf"\dot{{{base}}}", rf"\ddot{{{base}}}"
    for p in model.parameters + model.inputs:
        names[p] = _LATEX_NAMES.get(p.name, p.name)

    def tex(e: sp.Expr) -> str:
        return sp.latex(e, symbol_names=names)

    lines = [f"% spreadsim model {name}: M(q) \\ddot q = f(q, \\dot q, t, u)", r"\begin{align}"]
    lines.append(rf"T &= {tex(model.T)} \\")
    lines.append(rf"V &= {tex(model.V)} \\")
    lines.append(rf"D &= {tex(model.D)}")
    lines.append(r"\end{align}")
    residual = eom.residual()
    lines.append(r"\begin{align}")
    for i, q in enumerate(model.coordinates):
        end = r" \\" if i < len(model.coordinates) - 1 else ""
        lines.append(rf"&{tex(residual[i])} = 0 && ({names[q]}){end}")
    lines.append(r"\end{align}")
    return "\n".join(lines)
