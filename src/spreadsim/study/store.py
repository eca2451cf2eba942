"""The per-point result store of a study: one Parquet dataset keyed by design point.

Results are appended as their batch finishes, one Parquet file per batch written to a
temporary name and renamed into ``points/`` (atomic on POSIX), so a killed study leaves
only complete files; ``--resume`` reads the keys already present and computes only the
others. ``meta.json`` records the study hash the points belong to.
"""

from __future__ import annotations

import json
import os
import uuid
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from spreadsim.scenario import ScenarioError

from .evaluate import PointResult

__all__ = ["PointStore"]

#: columns every store row has besides the variables and responses
META_COLUMNS = ("key", "status", "error", "phase", "wall_s")


class PointStore:
    """Parquet store ``folder/points/*.parquet`` with one row per design point.

    Parameters
    ----------
    folder
        Study output folder.
    names, responses
        Variable and response column names.
    study_hash
        Identity of what determines a point's values (:func:`spreadsim.study.spec.study_hash`).
    resume
        Continue a store already in ``folder`` (it must belong to the same study); without
        it, a folder that already holds points is refused.
    """

    def __init__(
        self, folder: str | Path, names: Sequence[str], responses: Sequence[str], study_hash: str, resume: bool = False
    ) -> None:
        self.folder = Path(folder)
        self.parts = self.folder / "points"
        self.names = list(names)
        self.responses = list(responses)
        meta_path = self.folder / "meta.json"
        if meta_path.is_file():
            meta = json.loads(meta_path.read_text(encoding="utf-8"))
            if not resume:
                raise ScenarioError(
                    "",
                    f"{self.folder} already holds a study; pass --resume to continue it or choose another output folder",
                )
            if meta.get("study_hash") != study_hash:
                raise ScenarioError(
                    "",
                    f"{self.folder} holds points of a different study "
                    "(stage, base scenario, variables or responses changed); choose another output folder",
                )
        self.parts.mkdir(parents=True, exist_ok=True)
        meta_path.write_text(
            json.dumps({"study_hash": study_hash, "names": self.names, "responses": self.responses}, indent=2) + "\n",
            encoding="utf-8",
        )
        self._frames: list[pd.DataFrame] = [pd.read_parquet(p) for p in self._files()]
        self._done: set[str] = {k for f in self._frames for k in f["key"]}
        self._n_files = len(self._frames)
        self._cache: pd.DataFrame | None = None

    def _files(self) -> list[Path]:
        return sorted(self.parts.glob("*.parquet"))

    @property
    def done(self) -> set[str]:
        """Keys of the points stored (``ok``, ``invalid`` or ``failed``); do not modify."""
        return self._done

    def append(self, results: Sequence[PointResult], points: dict[str, tuple[Any, ...]], phase: str) -> int:
        """Store results not yet present (one Parquet file); returns how many were new."""
        rows = []
        for r in results:
            if r.key in self._done:
                continue
            row: dict[str, Any] = {
                "key": r.key,
                "status": r.status,
                "error": r.error,
                "phase": phase,
                "wall_s": r.wall_s,
            }
            for name, value in zip(self.names, points[r.key]):
                row[f"var:{name}"] = value
            for name in self.responses:
                row[f"resp:{name}"] = float(r.responses.get(name, np.nan))
            rows.append(row)
        if not rows:
            return 0
        frame = pd.DataFrame(rows)
        name = f"part-{self._n_files:06d}-{uuid.uuid4().hex[:8]}"
        tmp = self.parts / f".{name}.tmp"
        frame.to_parquet(tmp, index=False)
        os.replace(tmp, self.parts / f"{name}.parquet")
        self._n_files += 1
        self._frames.append(frame)
        self._cache = None
        self._done.update(row["key"] for row in rows)
        return len(rows)

    def frame(self) -> pd.DataFrame:
        """All stored rows (columns ``key, status, error, phase, wall_s``, the variables and
        the responses, in store order)."""
        return self._indexed().reset_index()

    def lookup(self, keys: Sequence[str]) -> pd.DataFrame:
        """Rows of ``keys`` in that order."""
        return self._indexed().loc[list(keys)].reset_index()

    def _indexed(self) -> pd.DataFrame:
        if self._cache is None:
            if self._frames:
                frame = pd.concat(self._frames, ignore_index=True)
            else:
                frame = pd.DataFrame(
                    columns=list(META_COLUMNS)
                    + [f"var:{n}" for n in self.names]
                    + [f"resp:{n}" for n in self.responses]
                )
            frame = frame.rename(columns=lambda c: c.split(":", 1)[1] if c.startswith(("var:", "resp:")) else c)
            if frame["key"].duplicated().any():
                raise RuntimeError("the point store holds a design point twice")
            self._cache = frame.set_index("key")
        return self._cache
