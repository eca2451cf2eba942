"""Design studies: design variables over a base scenario, designs of experiments,
sensitivity and optimization, run on dask.distributed with a resumable point store.

Typical use::

    from spreadsim.study import load_study, open_client, run_study, write_outputs

    spec = load_study("examples/study_beam_section.toml")
    with open_client() as client:
        result = run_study(spec, "out/study", client)
    write_outputs(result, "out/study")
"""

from __future__ import annotations

from .execute import open_client
from .run import StudyResult, run_study, study_dataset, write_outputs
from .spec import StudySpec, load_study, parse_study

__all__ = [
    "StudySpec",
    "StudyResult",
    "load_study",
    "parse_study",
    "open_client",
    "run_study",
    "study_dataset",
    "write_outputs",
]
