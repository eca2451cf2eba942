"""The OpenFOAM case directory of a :class:`~spreadsim.slosh.case.SloshCase`.

:func:`write_case` writes ``blockMeshDict``, ``setFieldsDict``, initial fields, transport
properties, the optional ``tabulatedAccelerationSource`` (``constant/fvOptions``) and the
function objects in ``system/functions`` (``#include``-d from ``controlDict``, so that
readers of ``controlDict`` do not parse hundreds of probe points). Dictionaries are
serialized with foamlib; :func:`_foam_value` turns the compact notation of this module
(``"uniform 0"``, ``"yes"``) into foamlib data.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .case import ALPHA, PHASE, WALL_PRESSURE_POINTS, SloshCase
from .loading import write_acceleration_table
from .rheology import viscosity_model_dict

__all__ = ["write_case", "function_objects"]


def _header(cls: str, obj: str, location: str) -> dict[str, Any]:
    return {"version": 2.0, "format": "ascii", "class": cls, "location": f'"{location}"', "object": obj}


_SWITCHES = {"yes": True, "no": False, "on": True, "off": False}


def _foam_value(value: Any) -> Any:
    """Turn the compact notation used here into foamlib data.

    ``"a b"`` becomes the token sequence ``a b``, ``"[0 1 -1 0 0 0 0]"`` a dimension set,
    ``"uniform X"`` the value X (for the field keywords that foamlib writes as uniform
    fields) and ``"yes"/"no"`` switches.
    """
    from foamlib import DimensionSet

    if isinstance(value, Mapping):
        return {k: _foam_value(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_foam_value(v) for v in value]
    if isinstance(value, str):
        if value in _SWITCHES:
            return _SWITCHES[value]
        if value.startswith("[") and value.endswith("]"):
            m, kg_len, t, temp, mol, cur, lum = (float(v) for v in value[1:-1].split())
            return DimensionSet(
                mass=m, length=kg_len, time=t, temperature=temp, moles=mol, current=cur, luminous_intensity=lum
            )
        if value.startswith("uniform "):
            raw = value[len("uniform ") :].strip()
            val: Any = [float(v) for v in raw.strip("()").split()] if raw.startswith("(") else float(raw)
            return np.array(val) if isinstance(val, list) else val  # foamlib writes "uniform" itself
        if " " in value:
            return tuple(_number_or_word(v) for v in value.split())
    return value


def _number_or_word(token: str) -> float | str:
    try:
        return float(token)
    except ValueError:
        return token


def _write(path: Path, content: Mapping[str, Any], cls: str = "dictionary") -> None:
    from foamlib import FoamFile

    path.parent.mkdir(parents=True, exist_ok=True)
    data = {"FoamFile": _header(cls, path.name, path.parent.name), **_foam_value(dict(content))}
    path.write_bytes(FoamFile.dumps(data, ensure_header=False) + b"\n")


def _boundary(case: SloshCase, kinds: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for patch in case.mesh.wall_patches:
        out[patch] = dict(kinds["wall"])
    out["atmosphere"] = dict(kinds["atmosphere"])
    if not case.mesh.is_3d:
        out["frontAndBack"] = {"type": "empty"}
    return out


def _initial_alpha(case: SloshCase) -> np.ndarray | None:
    """Cell phase fractions of a non-flat initial surface (None: let setFields fill)."""
    if case.surface_amplitude == 0.0:
        return None
    m = case.mesh
    if case.section.is_funnel:
        raise ValueError("an initial surface wave is only supported in the rectangular section")
    w = case.section.width
    # exact column average of fill + a cos(n pi x / W) over each column (analytic integral)
    xf = np.linspace(0.0, w, m.cells_x + 1)
    k = case.surface_mode * math.pi / w
    eta = case.section.fill_height + case.surface_amplitude * (np.sin(k * xf[1:]) - np.sin(k * xf[:-1])) / (
        k * np.diff(xf)
    )
    lo, hi = m.z_faces[:-1], m.z_faces[1:]
    frac = np.clip((eta[None, :] - lo[:, None]) / (hi - lo)[:, None], 0.0, 1.0)
    return frac.ravel()


def function_objects(case: SloshCase) -> dict[str, Any]:
    """Function objects of the run (written to ``system/functions``)."""
    m = case.mesh
    cols = case.sample_columns()
    rows = case.sample_rows()
    yc = m.y_centres
    zc = m.z_centres
    points = []
    for name, i in cols.items():
        xc = m.column_x(zc)[:, i]
        y = float(yc[rows[name]])
        points += [[float(x), y, float(z)] for x, z in zip(xc, zc)]
    sample = {"writeControl": "adjustableRunTime", "writeInterval": case.sample_interval}
    H = case.section.height
    zs = (np.arange(WALL_PRESSURE_POINTS) + 0.5) / WALL_PRESSURE_POINTS * H
    y_mid = float(yc[m.mid_row])
    w_left = [[float(case.section.x_bounds(z)[0]), y_mid, float(z)] for z in zs]
    w_right = [[float(case.section.x_bounds(z)[1]), y_mid, float(z)] for z in zs]
    xr, zr = case.reference_point
    y_ref = 0.5 * m.thickness if m.is_3d else 0.0  # 3D: moments about the floor centre (x_r, D/2, z_r)
    fo: dict[str, Any] = {
        "surfaceProbes": {
            "type": "probes",
            "libs": ['"libsampling.so"'],
            "fields": [ALPHA],
            "probeLocations": points,
            **sample,
        },
        "wallPressure": {
            "type": "patchProbes",
            "libs": ['"libsampling.so"'],
            "patches": ["leftWall", "rightWall"],
            "fields": ["p"],
            "probeLocations": w_left + w_right,
            **sample,
        },
        "volume": {
            "type": "volFieldValue",
            "libs": ['"libfieldFunctionObjects.so"'],
            "fields": [ALPHA],
            "operation": "volIntegrate",
            "regionType": "all",
            "writeFields": False,
            "log": False,
            "writeControl": "timeStep",
            "writeInterval": 1,
        },
    }
    groups = {"forces": list(m.wall_patches), "forcesLeft": ["leftWall"], "forcesRight": ["rightWall"]}
    for name, patches in groups.items():
        fo[name] = {
            "type": "forces",
            "libs": ['"libforces.so"'],
            "patches": patches,
            "rho": "rho",
            "CofR": [xr, y_ref, zr],
            "writeControl": "timeStep",
            "writeInterval": 1,
            "log": False,
        }
    return fo


def _write_mesh_dicts(system: Path, constant: Path, m: Any) -> None:
    """``blockMeshDict`` and, for a funnel, the cell order ``renumberMesh`` applies."""
    _write(system / "blockMeshDict", m.block_mesh_dict())
    if m.cell_order is not None:  # funnel: skewed cells at even indices (see mesh.py)
        _write(
            system / "renumberMeshDict",
            {
                "sortCoupledFaceCells": False,
                "writeMaps": False,
                "method": "manual",
                "manualCoeffs": {"dataFile": '"cellMap"'},
            },
        )
        (constant / "cellMap").parent.mkdir(parents=True, exist_ok=True)
        (constant / "cellMap").write_text(
            'FoamFile { version 2.0; format ascii; class labelList; location "constant"; object cellMap; }\n'
            f"{m.n_cells}\n(\n" + "\n".join(str(int(v)) for v in m.cell_order) + "\n)\n"
        )


def _control_dict(case: SloshCase) -> dict[str, Any]:
    """``controlDict``: interFoam to ``t_end`` with an adaptive step, ascii snapshots, the function objects."""
    return {
        "application": "interFoam",
        "startFrom": "latestTime",
        "startTime": 0,
        "stopAt": "endTime",
        "endTime": case.t_end,
        "deltaT": 1e-4,
        "writeControl": "adjustableRunTime",
        "writeInterval": case.write_interval,
        "purgeWrite": 0,
        "writeFormat": "ascii",
        "writePrecision": 8,
        "writeCompression": "off",
        "timeFormat": "general",
        "timePrecision": 8,
        "runTimeModifiable": "no",
        "adjustTimeStep": "yes",
        "maxCo": case.max_courant,
        "maxAlphaCo": case.max_courant,
        "maxDeltaT": min(case.sample_interval, case.max_time_step),
        "functions": {"#include": '"functions"'},
    }


def _write_numerics(system: Path, case: SloshCase) -> None:
    """``fvSchemes``, ``fvSolution`` and ``decomposeParDict``."""
    # the funnel's trapezoid layer has skewed, non-orthogonal cells: limit the correction
    sn_grad = "limited corrected 0.5" if case.section.is_funnel else "corrected"
    n_non_orth = 1 if case.section.is_funnel else 0
    _write(
        system / "fvSchemes",
        {
            "ddtSchemes": {"default": "Euler" if case.time_scheme == "euler" else "CrankNicolson 0.9"},
            "gradSchemes": {"default": "Gauss linear"},
            "divSchemes": {
                "div(rhoPhi,U)": "Gauss linearUpwind grad(U)",
                "div(phi,alpha)": "Gauss vanLeer",
                "div(phirb,alpha)": "Gauss linear",
                "div(((rho*nuEff)*dev2(T(grad(U)))))": "Gauss linear",
            },
            "laplacianSchemes": {"default": f"Gauss linear {sn_grad}"},
            "interpolationSchemes": {"default": "linear"},
            "snGradSchemes": {"default": sn_grad},
        },
    )
    _write(
        system / "fvSolution",
        {
            "solvers": {
                '"alpha.concrete.*"': {
                    "nAlphaCorr": 2,
                    "nAlphaSubCycles": 1,
                    "cAlpha": 1,
                    "MULESCorr": "yes",
                    "nLimiterIter": 5,
                    "solver": "smoothSolver",
                    "smoother": "symGaussSeidel",
                    "tolerance": 1e-8,
                    "relTol": 0,
                },
                '"pcorr.*"': {"solver": "PCG", "preconditioner": "DIC", "tolerance": 1e-5, "relTol": 0},
                "p_rgh": {"solver": "PCG", "preconditioner": "DIC", "tolerance": 1e-7, "relTol": 0.05},
                "p_rghFinal": {"solver": "PCG", "preconditioner": "DIC", "tolerance": 1e-7, "relTol": 0},
                '"U.*"': {"solver": "smoothSolver", "smoother": "symGaussSeidel", "tolerance": 1e-7, "relTol": 0},
            },
            "PIMPLE": {
                "momentumPredictor": "yes",
                "nOuterCorrectors": 1,
                "nCorrectors": 3,
                "nNonOrthogonalCorrectors": n_non_orth,
            },
            "relaxationFactors": {"equations": {'".*"': 1}},
        },
    )
    _write(
        system / "decomposeParDict",
        {
            "numberOfSubdomains": max(1, case.n_procs),
            "method": "simple",
            "coeffs": {"n": [max(1, case.n_procs), 1, 1]},
            "simpleCoeffs": {"n": [max(1, case.n_procs), 1, 1], "delta": 0.001},
        },
    )


def _set_fields_dict(case: SloshCase) -> dict[str, Any]:
    """``setFieldsDict``: concrete (moving at ``initial_velocity``) below the fill height, up to ``fill_width``."""
    fill_x = case.fill_width if case.fill_width is not None else case.section.width + 1.0
    return {
        "defaultFieldValues": ["volScalarFieldValue", ALPHA, 0, "volVectorFieldValue", "U", [0, 0, 0]],
        "regions": [
            "boxToCell",
            {
                "box": ([-1.0, -1.0, -1.0], [fill_x, 1.0e3, case.section.fill_height]),
                "fieldValues": [
                    "volScalarFieldValue",
                    ALPHA,
                    1,
                    "volVectorFieldValue",
                    "U",
                    [case.initial_velocity, 0, 0],
                ],
            },
        ],
    }


def _write_constant(constant: Path, case: SloshCase) -> None:
    """Gravity, the laminar two-phase transport properties and the hopper's acceleration source."""
    _write(
        constant / "g",
        {"dimensions": "[0 1 -2 0 0 0 0]", "value": [0.0, 0.0, -case.gravity]},
        cls="uniformDimensionedVectorField",
    )
    _write(constant / "turbulenceProperties", {"simulationType": "laminar"})
    _write(
        constant / "transportProperties",
        {
            "phases": [PHASE, "air"],
            PHASE: viscosity_model_dict(case.rheology),
            "air": {"transportModel": "Newtonian", "nu": case.air_viscosity, "rho": case.air_density},
            "sigma": case.surface_tension,
        },
    )
    if case.rotation and len(case.rotation) != len(case.acceleration):
        raise ValueError("rotation needs one row per acceleration row")
    if case.has_acceleration:
        acc = case.acceleration or ((0.0, 0.0, 0.0), (max(case.t_end, 1e-6), 0.0, 0.0))
        write_acceleration_table(
            constant / "acceleration.dat", acc, case.rotation, case.t_end, acceleration_y=case.acceleration_y
        )
        _write(
            constant / "fvOptions",
            {
                "hopperAcceleration": {
                    "type": "tabulatedAccelerationSource",
                    "active": "yes",
                    "tabulatedAccelerationSourceCoeffs": {"timeDataFileName": '"<constant>/acceleration.dat"'},
                }
            },
        )


def _write_initial_fields(zero: Path, case: SloshCase) -> None:
    """``0/U``, ``0/p_rgh`` and the phase fraction (non-uniform where the section needs it)."""
    wall_u = {"type": "noSlip"} if case.wall == "no_slip" else {"type": "slip"}
    _write(
        zero / "U",
        {
            "dimensions": "[0 1 -1 0 0 0 0]",
            "internalField": "uniform (0 0 0)",
            "boundaryField": _boundary(
                case,
                {"wall": wall_u, "atmosphere": {"type": "pressureInletOutletVelocity", "value": "uniform (0 0 0)"}},
            ),
        },
        cls="volVectorField",
    )
    _write(
        zero / "p_rgh",
        {
            "dimensions": "[1 -1 -2 0 0 0 0]",
            "internalField": "uniform 0",
            "boundaryField": _boundary(
                case,
                {
                    "wall": {"type": "fixedFluxPressure", "value": "uniform 0"},
                    "atmosphere": {"type": "totalPressure", "p0": ("uniform", 0.0)},
                },
            ),
        },
        cls="volScalarField",
    )
    alpha = _initial_alpha(case)
    alpha_bf = _boundary(
        case,
        {
            "wall": {"type": "zeroGradient"},
            "atmosphere": {"type": "inletOutlet", "inletValue": "uniform 0", "value": "uniform 0"},
        },
    )
    _write(
        zero / ALPHA,
        {"dimensions": "[0 0 0 0 0 0 0]", "internalField": "uniform 0", "boundaryField": alpha_bf},
        cls="volScalarField",
    )
    if alpha is not None:
        _write_nonuniform(zero / ALPHA, alpha)


def write_case(case: SloshCase, directory: str | Path) -> Path:
    """Write the OpenFOAM case of ``case`` into ``directory`` (created; must be empty).

    Returns
    -------
    pathlib.Path
        The case directory.
    """
    root = Path(directory)
    root.mkdir(parents=True, exist_ok=True)
    if any(root.iterdir()):
        raise FileExistsError(f"case directory {root} is not empty")
    system, constant, zero = root / "system", root / "constant", root / "0"
    _write_mesh_dicts(system, constant, case.mesh)
    _write(system / "controlDict", _control_dict(case))
    _write(system / "functions", function_objects(case))
    _write_numerics(system, case)
    _write(system / "setFieldsDict", _set_fields_dict(case))
    _write_constant(constant, case)
    _write_initial_fields(zero, case)
    (root / "case.foam").write_text("")
    return root


def _write_nonuniform(path: Path, values: np.ndarray) -> None:
    """Set ``internalField`` of a scalar field file to a nonuniform list (via foamlib)."""
    from foamlib import FoamFieldFile

    FoamFieldFile(path).internal_field = np.asarray(values, dtype=float)
