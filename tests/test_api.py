"""The public API: every name of ``spreadsim.__all__`` is found in one import, is the
object it names (not a module), and every public function's example runs as written."""

from __future__ import annotations

import doctest
import inspect

import pytest

import spreadsim

FUNCTIONS = [
    name for name in spreadsim.__all__ if name != "__version__" and inspect.isfunction(getattr(spreadsim, name))
]


def test_public_names_are_the_objects_not_modules():
    """``from spreadsim import simulate`` gives the function, also after its module was imported."""
    import importlib

    importlib.import_module("spreadsim.lagrange.simulation")
    from spreadsim import run_chain, simulate

    assert inspect.isfunction(simulate) and simulate.__name__ == "simulate"
    assert inspect.isfunction(run_chain)
    for name in spreadsim.__all__[1:]:
        assert not inspect.ismodule(getattr(spreadsim, name)), name
    assert set(FUNCTIONS) >= {
        "simulate",
        "linearize",
        "beam_modes",
        "solve_slosh",
        "vibration_analysis",
        "run_chain",
        "load_scenario",
    }


@pytest.mark.parametrize("name", FUNCTIONS)
@pytest.mark.heavy
def test_public_function_has_a_numpydoc_example_that_runs(name):
    """Each public function documents its parameters and carries an Examples section whose
    doctest passes (results compared as printed)."""
    function = getattr(spreadsim, name)
    doc = function.__doc__ or ""
    assert "Examples\n" in doc, f"{name}: no Examples section"
    tests = doctest.DocTestFinder(recurse=False).find(function, name, globs={})
    assert tests and tests[0].examples, f"{name}: no runnable example"
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in tests:
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{name}: {result.failed} of {result.attempted} example lines failed"
