"""The subcommands of ``spreadsim``, declared in one table.

Owns :data:`TABLE`: for every subcommand, in the order ``spreadsim --help`` lists them, its
name, one-line help, description and examples, the function that runs it
(``module:attribute``, imported only when the command runs, so that ``--help`` imports no
model) and its options in order: :class:`Arg` for one ``add_argument`` of its own,
:class:`Shared` for a group of common options of :mod:`spreadsim.commands.options`. The
skeleton that makes the parser of it is :mod:`spreadsim.commands.parser`.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from spreadsim.chain import registry
from spreadsim.model_names import ANALYTIC_MODELS, VIBRATION_MODELS

from .options import (
    PAPER_SCENARIO,
    add_allow_large,
    add_deprecated_flag,
    add_keep_failed,
    add_output_arguments,
    add_plots_argument,
    add_scenario_arguments,
    add_verbosity_arguments,
)

__all__ = [
    "Arg",
    "Shared",
    "Command",
    "TABLE",
    "DESCRIPTION",
    "EXAMPLES",
    "DEFAULT_PROFILES",
    "RUN_DESCRIPTION",
    "arg",
    "plots",
    "deprecated",
]


# --------------------------------------------------------------------------- the vocabulary
@dataclass(frozen=True)
class Arg:
    """One ``add_argument`` of a command: its names and keywords; ``computed`` returns more
    keywords when the parser is built (values read then: the stages of the registry)."""

    names: tuple[str, ...]
    options: Mapping[str, object] = field(default_factory=dict)
    computed: Callable[[], Mapping[str, object]] | None = None

    def add_to(self, parser: argparse.ArgumentParser) -> None:
        extra = self.computed() if self.computed is not None else {}
        parser.add_argument(*self.names, **self.options, **extra)


def arg(*names: str, computed: Callable[[], Mapping[str, object]] | None = None, **options: object) -> Arg:
    """:class:`Arg` written like ``add_argument``."""
    return Arg(names, options, computed)


@dataclass(frozen=True)
class Shared:
    """A group of common options: ``add(parser, *params, **keywords)``, a helper of
    :mod:`spreadsim.commands.options` (one name and help text in every command)."""

    add: Callable[..., None]
    params: tuple[object, ...] = ()
    keywords: Mapping[str, object] = field(default_factory=dict)

    def add_to(self, parser: argparse.ArgumentParser) -> None:
        self.add(parser, *self.params, **self.keywords)


#: ``SCENARIO``, ``--set`` and ``--allow-large``
SCENARIO = Shared(add_scenario_arguments)
#: ``-o/--output``, ``--force`` and ``--keep-failed``
OUTPUT = Shared(add_output_arguments)
#: ``-q/--quiet`` and ``-v/--verbose``
VERBOSITY = Shared(add_verbosity_arguments)
KEEP_FAILED = Shared(add_keep_failed)
ALLOW_LARGE = Shared(add_allow_large)


def plots(what: str) -> Shared:
    """``--no-plots``, saying that the command then leaves out ``what``."""
    return Shared(add_plots_argument, (what,))


def deprecated(flag: str, replacement: str, dest: str) -> Shared:
    """The hidden old flag name ``flag`` setting ``dest``, with a note naming ``replacement``."""
    return Shared(add_deprecated_flag, (flag, replacement), {"dest": dest})


@dataclass(frozen=True)
class Command:
    """One subcommand: what ``--help`` says of it, the function that runs it
    (``module:attribute``, called with the parsed arguments, returning the exit code) and its options."""

    name: str
    help: str
    description: str
    examples: tuple[tuple[str, str], ...]
    function: str
    arguments: tuple[Arg | Shared, ...]


# --------------------------------------------------------------------------- the program
#: What ``spreadsim --help`` says about the program (plain text, like every help text).
DESCRIPTION = (
    "Dynamics of heavy-duty concrete spreaders: Lagrange models, beam FE, slosh CFD (OpenFOAM), "
    "flexible multibody (exudyn), vibration analysis and motion planning. One subcommand per stage; "
    "'spreadsim run' runs the whole chain with caching and writes an HTML report."
)

#: Examples of ``spreadsim --help``.
EXAMPLES = (
    ("spreadsim init my_project", "write the paper's spreader scenario as my_project/scenario.toml"),
    ("spreadsim run paper -o out --fast", "the whole chain on the built-in paper scenario, coarse (about 2 min)"),
    ("spreadsim simulate my_project/scenario.toml -o sim --set drive.x.v_max=0.5", "one model, one changed value"),
    ("spreadsim COMMAND --help", "the options of one command"),
)

#: the default of ``spreadsim plan --profiles``
DEFAULT_PROFILES = ("trapezoid", "zv", "zvd", "ei", "optimal")

#: The description of ``spreadsim run --help`` (plain text).
RUN_DESCRIPTION = (
    "Run every stage of the chain on a scenario, in dependency order: equations, the rigid5 and flex7 "
    "simulations, the slosh CFD, the beam FE, the multibody model, the vibration analysis and the motion "
    "plan. Each stage writes OUT/<stage>/ (NetCDF, CSV, figures, summary.json) and OUT/logs/<stage>.log; "
    "OUT/summary.json merges the stages' summaries and OUT/report.html shows them.\n\n"
    "Results are cached: a stage runs again only when a scenario value it read, a result it consumed or "
    "its code changed (docs/run.md)."
)


def _stage_names() -> list[str]:
    """The stages of the chain, read when the parser is built (tests swap the registry's STAGES)."""
    return [s.name for s in registry.STAGES]


def _only_choices() -> dict[str, object]:
    names = _stage_names()
    return {"choices": names, "help": f"run only these stages ({', '.join(names)}); repeatable"}


def _skip_choices() -> dict[str, object]:
    return {"choices": _stage_names()}


# --------------------------------------------------------------------------- the table
#: Every subcommand, in the order ``spreadsim --help`` lists them.
TABLE: tuple[Command, ...] = (
    Command(
        "init",
        help="write the paper's spreader scenario (commented TOML) into DIR",
        description="Write the scenario of the paper's concrete spreader as a TOML file, every value with a comment "
        "giving its meaning and SI unit. Edit it and pass it as SCENARIO to the other commands "
        "(docs/scenario.md describes every key).",
        examples=(
            ("spreadsim init my_project", "write my_project/scenario.toml"),
            ("spreadsim init my_project --name long_beam.toml", "a second scenario beside it"),
            ("spreadsim run my_project/scenario.toml -o my_project/out --fast", "then run the chain on it"),
        ),
        function="spreadsim.commands.init:run",
        arguments=(
            arg("directory", metavar="DIR", help="folder of the scenario file (made if it does not exist)"),
            arg("--name", default="scenario.toml", help="file name inside DIR (default scenario.toml)"),
            arg("--force", action="store_true", help="overwrite an existing file of that name"),
        ),
    ),
    Command(
        "equations",
        help="print the derived equations of motion M(q) q'' = f",
        description="Derive the equations of motion of an analytic model with Lagrange's equations (sympy) and print "
        "them: M(q) q'' = f(q, q', t), with the coordinates, parameters and inputs and their meaning.",
        examples=(
            ("spreadsim equations", "the rigid5 model as LaTeX"),
            ("spreadsim equations --model flex7 --format json -o flex7.json", "the flex7 model as JSON, into a file"),
        ),
        function="spreadsim.commands.equations:run",
        arguments=(
            arg(
                "--model",
                choices=ANALYTIC_MODELS,
                default="rigid5",
                help="analytic model: rigid5 (5-DOF liquid-solid, rigid rails) or flex7 (7-DOF, elastic beams); "
                "default rigid5",
            ),
            arg(
                "--format",
                choices=("latex", "json"),
                default="latex",
                help="latex (equations, default) or json (mass matrix, forcing, symbols and their descriptions)",
            ),
            arg(
                "-o",
                "--output",
                metavar="FILE",
                help="write to FILE instead of standard output (a new file, or an earlier output of this command)",
            ),
        ),
    ),
    Command(
        "simulate",
        help="simulate an analytic Lagrange model (rigid5 or flex7)",
        description="Integrate the equations of motion of an analytic model over simulation.t_end (compiled "
        "Dormand-Prince 5(4)) and write OUT/timeseries.nc and OUT/timeseries.csv (every state, drive "
        "force, energy and hopper position, with units), OUT/summary.json (peak and residual sway, "
        "solver statistics) and figures.",
        examples=(
            ("spreadsim simulate paper -o sim", "the rigid5 model of the paper's spreader"),
            (
                "spreadsim simulate paper --model flex7 -o sim7 --set drive.x.v_max=0.5",
                "the flexible-beam model, slower trolley",
            ),
            ("spreadsim simulate my_scenario.toml --model flex7 -o sim7 --no-plots", "data files only"),
        ),
        function="spreadsim.commands.simulate:run",
        arguments=(
            SCENARIO,
            arg("--model", choices=ANALYTIC_MODELS, default="rigid5", help="analytic model (default rigid5)"),
            OUTPUT,
            arg("--fast", action="store_true", help="looser tolerance (rtol >= 1e-6) for a first look"),
            plots("PNG figures"),
            VERBOSITY,
        ),
    ),
    Command(
        "beam",
        help="hex mesh, modes, Craig-Bampton reduction and open modal file of a cart beam",
        description="Mesh the cart beam (I-beam + guide rail + rack) with HexS2 solids, compute its modes, "
        "reduce it (Craig-Bampton) and write OUT/beam_modal.npz (the modal file of the multibody model, "
        "docs/modal-file.md), VTU files for ParaView, figures and OUT/summary.json.",
        examples=(
            ("spreadsim beam paper -o beam --fast", "coarse mesh, a first look (seconds)"),
            (
                "spreadsim beam paper -o beam --moving-load 0.5",
                "also the trolley crossing at 0.5 m/s (dynamic amplification)",
            ),
            (
                "spreadsim beam paper -o beam --set machine.beams.section.height=0.6 --no-plots",
                "a deeper section, data files only",
            ),
        ),
        function="spreadsim.commands.beam:run",
        arguments=(
            SCENARIO,
            OUTPUT,
            arg(
                "--moving-load",
                type=float,
                default=None,
                metavar="SPEED",
                help="also run the trolley weight across the simply supported beam at SPEED [m/s] "
                "(OUT/moving_load.csv)",
            ),
            arg("--fast", action="store_true", help="coarse mesh for a quick look"),
            plots("PNG figures"),
            VERBOSITY,
        ),
    ),
    Command(
        "run",
        help="run the whole chain (all stages) on a scenario, with caching and a report",
        description=RUN_DESCRIPTION,
        examples=(
            ("spreadsim run paper -o out --fast", "the paper's spreader, coarse meshes and short times (about 2 min)"),
            ("spreadsim run paper -o out", "full resolution (about 8 min, mostly CFD and multibody)"),
            (
                "spreadsim run paper -o out --fast --set drive.x.v_max=0.5",
                "again with one change: only the stages that read it run",
            ),
            ("spreadsim run paper -o out --only simulate_rigid5 --only simulate_flex7", "two stages only"),
        ),
        function="spreadsim.commands.run:run",
        arguments=(
            SCENARIO,
            arg("-o", "--output", required=True, metavar="OUT", help="output folder; each stage writes OUT/<stage>/"),
            arg("--only", action="append", default=[], metavar="STAGE", computed=_only_choices),
            arg(
                "--skip",
                action="append",
                default=[],
                metavar="STAGE",
                help="skip these stages (and what needs them); repeatable",
                computed=_skip_choices,
            ),
            arg("--fast", action="store_true", help="coarse meshes and short times for a first look"),
            arg(
                "--force",
                action="store_true",
                help="re-run the selected stages even if their cached results are current",
            ),
            arg("--no-report", dest="report", action="store_false", help="do not write OUT/report.html"),
            KEEP_FAILED,
            VERBOSITY,
        ),
    ),
    Command(
        "report",
        help="rebuild OUT/report.html from the results of 'spreadsim run'",
        description="Rebuild the HTML report of a chain run from the files in its output folder (summaries, figures, "
        "equations), without running any stage. 'spreadsim run' writes it anyway; this is for a page "
        "elsewhere or after a run with --no-report.",
        examples=(
            ("spreadsim report out", "rewrite out/report.html"),
            ("spreadsim report out --html /tmp/spreader.html", "the page somewhere else"),
            ("spreadsim report out --pdf", "also print it to out/report.pdf (headless Chromium)"),
        ),
        function="spreadsim.commands.report:run",
        arguments=(
            arg("output", metavar="OUT", help="output folder of 'spreadsim run'"),
            arg(
                "--html",
                metavar="FILE",
                help="write the page here instead of OUT/report.html (a new file, or an earlier spreadsim report)",
            ),
            arg(
                "--pdf",
                action="store_true",
                help="also print the page to OUT/report.pdf (beside --html FILE: FILE with .pdf) with headless "
                "Chromium, folded parts open",
            ),
        ),
    ),
    Command(
        "slosh",
        help="free-surface CFD of the concrete in the hopper (interFoam); or --case dambreak",
        description="Simulate the sloshing of the concrete in the hopper during the scenario's move with OpenFOAM's "
        "interFoam (2D section or 3D box, Newtonian or Bingham/Herschel-Bulkley concrete) and write the "
        "surface elevations, wall loads (loads.csv for the multibody model), wall pressures, volume, "
        "OUT/slosh.nc, the equivalent slosh model calibrated on the run (slosh_model.json), figures, VTK "
        "files and OUT/summary.json. Needs OpenFOAM on PATH.\n\n"
        "With --case dambreak it runs the Martin & Moyce (1952) dam-break validation instead (no SCENARIO).",
        examples=(
            ("spreadsim slosh paper -o slosh --fast", "coarse mesh and a short run (under a minute)"),
            ("spreadsim slosh paper -o slosh --set concrete.viscosity=60", "a stiffer concrete, full resolution"),
            ("spreadsim slosh --case dambreak -o dambreak --fast", "the dam-break validation"),
        ),
        function="spreadsim.commands.slosh:run",
        arguments=(
            arg(
                "scenario",
                metavar="SCENARIO",
                nargs="?",
                default=None,
                help=f"scenario TOML file, or '{PAPER_SCENARIO}' for the built-in paper spreader",
            ),
            arg(
                "--set",
                dest="overrides",
                action="append",
                default=[],
                metavar="KEY=VALUE",
                help="override a scenario value (dotted key, TOML value), repeatable",
            ),
            arg(
                "--case",
                choices=["scenario", "dambreak"],
                default="scenario",
                help="'dambreak': the Martin & Moyce (1952) validation instead of the scenario",
            ),
            OUTPUT,
            ALLOW_LARGE,
            arg("--fast", action="store_true", help="coarse mesh and a short run (smoke run)"),
            plots("PNG/GIF figures and the VTK export"),
            deprecated("--no-figures", "--no-plots (it also skips the VTK export)", dest="no_figures"),
            deprecated("--no-vtk", "--no-plots (it also skips the figures)", dest="no_vtk"),
            VERBOSITY,
        ),
    ),
    Command(
        "rheology",
        help="yield stress from the slump-flow diameter (Roussel & Coussot 2005)",
        description="Estimate the yield stress of fresh concrete from the final spread diameter of a slump-flow test "
        "(EN 12350-8) with Roussel & Coussot's thin-layer formula tau0 = 225 rho g V^2 / (128 pi^2 R^5), "
        "and print the --set options that give it to the CFD (Bingham concrete).",
        examples=(
            ("spreadsim rheology --slump-flow 650", "a 650 mm spread (values above 5 are millimetres)"),
            ("spreadsim rheology --slump-flow 0.7 --density 2300 --json", "as JSON, for a script"),
        ),
        function="spreadsim.commands.rheology:run",
        arguments=(
            arg(
                "--slump-flow",
                dest="slump_flow",
                type=float,
                required=True,
                metavar="D",
                help="final spread diameter [m] (values > 5 are read as mm)",
            ),
            arg("--density", type=float, default=2400.0, help="concrete density [kg/m^3] (default 2400)"),
            arg("--volume", type=float, default=None, help="sample volume [m^3] (default: Abrams cone, 5.5 L)"),
            arg("--json", action="store_true", help="print the result as JSON"),
        ),
    ),
    Command(
        "study",
        help="design study: DOE, sensitivity and optimization over design variables (dask)",
        description="Evaluate a stage (simulate, beam, multibody, vibration, ...) at many points of a design space "
        "described by a study file: a design of experiments, a Sobol or Morris sensitivity analysis, or an "
        "optimization (pymoo), in parallel on a dask cluster. Every finished point is stored in OUT, so an "
        "interrupted study continues with --resume. Writes OUT/results.parquet, results.csv, study.nc, "
        "OUT/summary.json and figures (docs/study.md).",
        examples=(
            ("spreadsim study examples/study_beam_section.toml -o study", "the example study on one worker per core"),
            ("spreadsim study examples/study_beam_section.toml -o study --resume", "continue an interrupted study"),
            (
                "spreadsim study my_study.toml -o study --scheduler tcp://10.0.0.5:8786 --set design.samples=64",
                "on an existing dask cluster, more samples",
            ),
        ),
        function="spreadsim.commands.study:run",
        arguments=(
            arg("study", metavar="STUDY", help="study TOML file (see docs/study.md)"),
            arg("-o", "--output", required=True, metavar="OUT", help="output folder (holds the resumable point store)"),
            arg(
                "--scheduler",
                metavar="ADDR",
                default=None,
                help="address of an existing dask scheduler (default: a LocalCluster, one worker per core)",
            ),
            arg(
                "--workers",
                type=int,
                default=None,
                metavar="N",
                help="workers of the LocalCluster (default: one per core)",
            ),
            arg(
                "--set",
                dest="overrides",
                action="append",
                default=[],
                metavar="KEY=VALUE",
                help="override a study-file value (dotted key, TOML value), repeatable; e.g. design.samples=8",
            ),
            arg(
                "--resume",
                action="store_true",
                help="continue the study in OUT, computing only the points not stored yet",
            ),
            plots("figures"),
            VERBOSITY,
            deprecated("--no-progress", "--quiet", dest="quiet"),
            arg(
                "--force",
                action="store_true",
                help="write into OUT even if it holds files of no study (they are kept)",
            ),
            ALLOW_LARGE,
            KEEP_FAILED,
        ),
    ),
    Command(
        "vibration",
        help="linear vibration analysis: modes, FRF, PSD, participation, energy, state space",
        description="Linearize a model about its operating point and analyse it: damped and undamped modes with "
        "names, effective masses and participation factors, frequency responses, the output PSD under a "
        "white input (checked against a simulated random response), modal energies, frequency maps over "
        "trolley position and fill level, and the state-space model. Writes OUT/vibration.nc, modes.csv, "
        "mode_table.csv, effective_mass.csv, modal_energy.csv, statespace.npz/.json, figures, for the multibody "
        "model mode_shapes/*.vtu, and OUT/summary.json (docs/vibration.md). Mode numbers are 1-based; a mode "
        "has one number and one name in every file.",
        examples=(
            ("spreadsim vibration paper -o vib --fast", "the flex7 model, shorter random-response check"),
            (
                "spreadsim vibration paper --model rigid5 -o vib5 --set vibration.frf_output='theta_x'",
                "another model and output",
            ),
            (
                "spreadsim vibration paper --model multibody -o vibmb --modal-file beam/beam_modal.npz",
                "the multibody model on a given modal file",
            ),
        ),
        function="spreadsim.commands.vibration:run",
        arguments=(
            SCENARIO,
            arg("--model", choices=VIBRATION_MODELS, default="flex7", help="model to linearize (default flex7)"),
            OUTPUT,
            arg(
                "--modal-file",
                metavar="FILE",
                default=None,
                help="beam modal file (beam_modal.npz of 'spreadsim beam') for --model multibody; "
                "without it (and multibody.modal_file) the beam FE is computed into OUT/beam",
            ),
            arg(
                "--slosh-model",
                metavar="FILE",
                default=None,
                help="calibrated slosh model (slosh_model.json of 'spreadsim slosh') for vibration.slosh_modes; "
                "without it slosh.rom_damping_ratio is used",
            ),
            arg("--fast", action="store_true", help="shorter random-response check and coarser maps"),
            plots("PNG figures and the mode-shape files"),
            VERBOSITY,
        ),
    ),
    Command(
        "multibody",
        help="flexible multibody model (exudyn): beams from the modal file, wheels, drives, concrete loads",
        description="Simulate the spreader as a flexible multibody system with exudyn: the cart beams as reduced "
        "flexible bodies from the beam FE's modal file, trolley and cart on wheels with rail contact, "
        "rack-and-pinion drives with their speed controllers, the hanging hopper and the concrete's loads "
        "(none, one-way, or two-way coupled). Writes OUT/timeseries.nc, OUT/summary.json, figures and "
        "VTU files (docs/multibody.md).",
        examples=(
            ("spreadsim multibody paper -o mb --fast", "coarse beams and at most 5 s, the concrete riding rigidly"),
            (
                "spreadsim multibody paper -o mb --coupling oneway --modal-file beam/beam_modal.npz "
                "--loads slosh/loads.csv",
                "the CFD's wall loads on the hopper, beams of an earlier 'spreadsim beam'",
            ),
            (
                "spreadsim multibody paper -o mb2 --coupling twoway --slosh-model slosh/slosh_model.json",
                "the calibrated slosh model's modes as bodies on the hopper",
            ),
        ),
        function="spreadsim.commands.multibody:run",
        arguments=(
            SCENARIO,
            OUTPUT,
            arg(
                "--coupling",
                choices=("none", "oneway", "twoway", "twoway-cfd"),
                default="twoway",
                help="concrete loads: twoway (default: the equivalent slosh model's modes as bodies in the frame of "
                "the hopper on its hanger, --slosh-model if given); none (rigid concrete); oneway (the paper's "
                "route: --loads, else excitation.hopper_force_table, else the equivalent slosh model driven by the "
                "two-way run's hopper motion); twoway-cfd (co-simulation with the CFD itself in the hopper frame, "
                "slow: for short runs)",
            ),
            arg(
                "--modal-file",
                metavar="FILE",
                default=None,
                help="beam modal file (beam_modal.npz of 'spreadsim beam'); without it (and multibody.modal_file) "
                "the beam FE is computed into OUT/beam",
            ),
            arg(
                "--loads",
                metavar="FILE",
                default=None,
                help="CFD wall loads (loads.csv of 'spreadsim slosh' with slosh.loading = 'acceleration') for "
                "--coupling oneway",
            ),
            arg(
                "--slosh-model",
                metavar="FILE",
                default=None,
                help="calibrated slosh model (slosh_model.json of 'spreadsim slosh')",
            ),
            arg("--fast", action="store_true", help="coarse beam mesh and at most 5 s for a first look"),
            plots("figures and VTU files"),
            VERBOSITY,
        ),
    ),
    Command(
        "plan",
        help="compare move profiles (trapezoid, ZV, ZVD, EI and optimal input shapers) for residual sway on the models",
        description="Shape the scenario's move with input shapers designed on the hopper's sway mode and compare move "
        "time and residual sway (and slosh) on flex7 and, with --check, the multibody model and the CFD. Writes "
        "OUT/profiles.csv, figures and OUT/summary.json (docs/motion.md).",
        examples=(
            ("spreadsim plan paper -o plan", "every profile on flex7"),
            (
                "spreadsim plan paper -o plan --profiles trapezoid,zv --check flex7,multibody",
                "two profiles, also on the multibody model",
            ),
            ("spreadsim plan paper -o plan_y --axis y", "the cart's move instead of the trolley's"),
        ),
        function="spreadsim.commands.plan:run",
        arguments=(
            SCENARIO,
            OUTPUT,
            arg(
                "--axis",
                choices=("x", "y"),
                default="x",
                help="the drive whose move is shaped (default x, the trolley)",
            ),
            arg(
                "--profiles",
                default=",".join(DEFAULT_PROFILES),
                metavar="LIST",
                help="comma-separated profiles among trapezoid, zv, zvd, ei, optimal (default all)",
            ),
            arg(
                "--check",
                default="flex7",
                metavar="LIST",
                help="comma-separated models among flex7, multibody, slosh (default flex7; the CFD takes minutes per "
                "profile)",
            ),
            plots("PNG figures"),
            VERBOSITY,
        ),
    ),
)
