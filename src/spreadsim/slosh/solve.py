"""One verb joining the case and the engine: :func:`solve` a :class:`SloshCase`."""

from __future__ import annotations

import logging
import time
from pathlib import Path

from spreadsim.artifacts import ProgressCallback
from spreadsim.deprecation import renamed
from spreadsim.errors import StageError

from .case import SloshCase, three_d_warning
from .foam import write_case
from .result import SloshResult, read_result
from .run import STAGE, check_openfoam, log_tail, run_solver, run_utility

__all__ = ["solve_slosh", "make_mesh"]

log = logging.getLogger(__name__)


def solve_slosh(
    case: SloshCase,
    workdir: str | Path,
    progress: ProgressCallback | None = None,
    timeout: float | None = None,
    depth: float = 1.0,
) -> SloshResult:
    """Write, mesh, initialize and run ``case`` in ``workdir`` and read its results.

    Parameters
    ----------
    case
        The CFD case.
    workdir
        Empty (or new) directory that becomes the OpenFOAM case.
    progress
        Called as ``progress(t, case.t_end, "s simulated")`` after each solver step
        (``t``: the simulated time [s]).
    timeout
        Wall-time limit of the solver [s].
    depth
        Hopper depth along Y [m], to scale per-metre loads of the 2D section to the whole
        hopper (the 3D box has its own depth and gives totals).

    Raises
    ------
    spreadsim.errors.StageError
        OpenFOAM missing, a failed utility, a diverged or killed solver (with the log tail).

    Examples
    --------
    >>> import tempfile, spreadsim
    >>> small = spreadsim.with_values(spreadsim.load_scenario(None), {"slosh.cells_x": 16, "slosh.cells_z": 12, "slosh.t_end": 0.2})
    >>> with tempfile.TemporaryDirectory() as folder:  # spreadsim.solve_slosh is this function
    ...     result = spreadsim.solve_slosh(spreadsim.slosh_case(small), folder)
    >>> round(float(result.t[-1]), 2)
    0.2
    """
    check_openfoam(parallel=case.n_procs > 1)
    if case.mesh.is_3d:
        log.warning(three_d_warning(case))  # printed on stderr when logging is not configured (the CLI)
    root = Path(workdir)
    t0 = time.perf_counter()
    write_case(case, root)
    py_time = time.perf_counter() - t0
    make_mesh(case, root)
    info = run_solver(root, "interFoam", n_procs=case.n_procs, t_end=case.t_end, progress=progress, timeout=timeout)
    t1 = time.perf_counter()
    try:
        result = read_result(root, case, info, depth=depth)
    except (ValueError, FileNotFoundError, IndexError) as exc:
        raise StageError(STAGE, f"cannot read the solver output: {exc}", log_tail(info.log)) from exc
    result.python_time = py_time + time.perf_counter() - t1
    return result


def make_mesh(case: SloshCase, root: Path) -> None:
    """Mesh a written case and set its initial fields: blockMesh, renumberMesh (funnel), setFields.

    The funnel mesh is renumbered so that its skewed cells sit at even cell indices, where
    the v1912 package's ``fvc::reconstruct`` is exact (see :mod:`spreadsim.slosh.mesh`).
    """
    run_utility(root, "blockMesh")
    if case.mesh.cell_order is not None:
        run_utility(root, "renumberMesh", ["-overwrite", "-dict", "system/renumberMeshDict"])
    if case.uses_set_fields:
        run_utility(root, "setFields")


#: the old name, for one release
solve = renamed("spreadsim.slosh.solve.solve", solve_slosh)
