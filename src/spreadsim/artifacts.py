"""Results that stages hand to each other: named files with their content hashes.

A stage declares the artifacts it produces (``Stage.produces``: name -> file in its
folder, e.g. ``"modal_file": "beam_modal.npz"``) and the stages whose artifacts it may
consume (``Stage.uses``; an artifact is named ``"stage.name"``, e.g.
``"beam.modal_file"``). The chain gives each stage a
:class:`StageInputs` holding the artifacts of its finished upstream stages; a standalone
command builds one from its options (``--modal-file``, ``--slosh-model``, ``--loads``).
The stage asks for what it uses, :meth:`StageInputs.get` records it, and the chain keys
the stage's cache on the hashes of exactly those artifacts.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from .dependencies import file_digest

__all__ = ["Artifact", "StageInputs", "StageOptions", "ProgressCallback", "ARTIFACT_DESCRIPTIONS"]

#: What each artifact of the chain is (``stage.name`` -> text for the report and errors).
ARTIFACT_DESCRIPTIONS: dict[str, str] = {
    "beam.modal_file": "open modal file of the cart beam (normal modes, static shapes, Craig-Bampton matrices; docs/modal-file.md)",
    "slosh.slosh_model": "equivalent spring-mass slosh model calibrated from the CFD run (slosh_model.json)",
    "slosh.loads": "wall loads of the concrete on the hopper from the CFD run (loads.csv)",
    "slosh.summary": "the CFD run's summary (its loading, mesh and fitted modes)",
    "slosh.netcdf": "the CFD run's series and free-surface profile eta(t, x) (slosh.nc), drawn in the hopper of the multibody animation",
}


@dataclass(frozen=True)
class Artifact:
    """One file handed from a stage (or given by the user) to another stage.

    Attributes
    ----------
    name
        ``"stage.artifact"``, e.g. ``"beam.modal_file"``.
    path
        The file.
    origin
        Where it came from (``"stage beam"``, ``"--modal-file"``), for messages.
    """

    name: str
    path: Path
    origin: str = ""

    def digest(self) -> str:
        """SHA-256 of the file's content."""
        return file_digest(self.path)


@dataclass
class StageInputs:
    """The artifacts a stage may consume; remembers which it did.

    Parameters
    ----------
    available
        Artifact name -> :class:`Artifact`.
    """

    available: Mapping[str, Artifact] = field(default_factory=dict)
    used: dict[str, str] = field(default_factory=dict)

    @classmethod
    def from_paths(cls, paths: Mapping[str, str | Path | None], origin: str = "") -> StageInputs:
        """Inputs from ``name -> path`` (``None`` entries left out)."""
        return cls(
            {name: Artifact(name, Path(p).resolve(), origin or name) for name, p in paths.items() if p is not None}
        )

    def get(self, name: str) -> Path | None:
        """The file of artifact ``name`` (recorded as used), or None when not available."""
        art = self.available.get(name)
        if art is None:
            return None
        if not art.path.is_file():
            raise FileNotFoundError(f"{name} from {art.origin}: {art.path} does not exist")
        self.used[name] = art.digest()
        return art.path

    def has(self, name: str) -> bool:
        """Whether artifact ``name`` is available (not a use of it)."""
        return name in self.available

    def origin(self, name: str) -> str:
        """Where artifact ``name`` came from (``""`` if not available)."""
        art = self.available.get(name)
        return art.origin if art is not None else ""

    def __contains__(self, name: object) -> bool:
        return name in self.available


#: ``callback(done, total, unit)``: a stage reports that ``done`` of ``total`` (in ``unit``,
#: e.g. ``"s simulated"`` or ``"iterations"``) is finished. The one progress signature of
#: spreadsim: the chain's progress display takes it (``StageOptions.on_progress``), and so
#: does every function that reports progress (``progress=``), down to the CFD solver's run.
ProgressCallback = Callable[[float, float, str], None]


@dataclass(frozen=True)
class StageOptions:
    """Options every stage understands.

    Attributes
    ----------
    fast
        Coarse meshes and short times, for a first look.
    inputs
        The artifacts the stage may consume (of its finished upstream stages, or given on
        the command line); the stage asks for each by name.
    on_progress
        Progress sink of the chain's single progress display, or None; a stage hands it
        on as the ``progress=`` of what it calls (the same :data:`ProgressCallback`).
    """

    fast: bool = False
    inputs: StageInputs = field(default_factory=StageInputs)
    on_progress: ProgressCallback | None = None
