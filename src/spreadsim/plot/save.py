"""Saving a figure: a PNG for the files and an SVG beside it for the report.

The PNG (at least :data:`PNG_DPI`) is the file to open, mail or put in a document; the
SVG of the same figure stays sharp at any zoom and is what the HTML report shows. Dense
cell fields are drawn ``rasterized`` (pixels inside the SVG, axes and text as vectors); a
figure whose SVG still grows beyond :data:`SVG_MAX_BYTES` (3D drawings of many polygons)
keeps only its PNG, so the report stays a reasonable size.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = ["save_figure", "PNG_DPI", "SVG_MAX_BYTES"]

#: Resolution of every PNG figure [dots per inch].
PNG_DPI = 150
#: Largest SVG kept beside its PNG [bytes]; a larger one is removed (the PNG stands alone).
SVG_MAX_BYTES = 1_500_000


def save_figure(fig: Any, path: str | Path, dpi: float = PNG_DPI, svg: bool = True, **kwargs: Any) -> Path:
    """Write ``fig`` as ``path`` (PNG, at least :data:`PNG_DPI`) and, with ``svg``, as the
    same name with ``.svg`` (kept when at most :data:`SVG_MAX_BYTES`).

    Parameters
    ----------
    fig
        A matplotlib figure.
    path
        The PNG file.
    dpi
        PNG resolution; raised to :data:`PNG_DPI` if lower.
    svg
        Also write the SVG (False: the figure is known to be too heavy for vector output).
    **kwargs
        Passed to ``savefig`` (``bbox_inches``, ``facecolor``, ...).

    Returns
    -------
    Path
        The PNG file.
    """
    path = Path(path)
    fig.savefig(path, dpi=max(float(dpi), PNG_DPI), **kwargs)
    vector = path.with_suffix(".svg")
    if svg:
        # artists drawn with rasterized=True (cell fields) become pixels at the PNG's resolution
        fig.savefig(vector, format="svg", dpi=max(float(dpi), PNG_DPI), metadata={"Date": None}, **kwargs)
        if vector.stat().st_size > SVG_MAX_BYTES:
            vector.unlink()
    elif vector.exists():
        vector.unlink()
    return path
