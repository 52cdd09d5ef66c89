"""The skin area each vertex of a tactile skin mesh stands for.

MuJoCo's ``tactile`` sensor reports one penetration depth per vertex of its skin mesh. Under a
Winkler foundation (pressure proportional to local indentation) a vertex's share of a contact's
force is its depth times the skin area around it. The builtin ``plate`` mesh has equal areas;
the builtin ``wedge`` (a dome) is a rows x cols grid of directions whose cells differ several
fold (nearly a hemisphere: the cells shrink towards two of its edges), so its areas matter.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from inhand.errors import ConfigError

__all__ = ["grid_vertex_areas_m2"]

FloatArray = NDArray[np.float64]


def grid_vertex_areas_m2(p: FloatArray) -> FloatArray:
    """Area each vertex of a (rows, cols, 3) grid of surface points stands for, m^2.

    A quarter of every grid cell the vertex is a corner of, each cell's area taken from its
    diagonals (0.5 |d1 x d2|, exact for a planar quadrilateral). Edge and corner vertices get
    the halves and quarters their cells give; the areas sum to the cells' total.

    Returns:
        shape (rows, cols).
    """
    p = np.asarray(p, dtype=float)
    if p.ndim != 3 or p.shape[2] != 3 or p.shape[0] < 2 or p.shape[1] < 2:
        raise ConfigError(f"need a (rows >= 2, cols >= 2, 3) grid of points, got {p.shape}")
    d1 = p[1:, 1:] - p[:-1, :-1]
    d2 = p[1:, :-1] - p[:-1, 1:]
    cell = 0.5 * np.linalg.norm(np.cross(d1, d2), axis=-1)  # (rows - 1, cols - 1)
    area = np.zeros(p.shape[:2])
    for di in (0, 1):
        for dj in (0, 1):
            area[di : di + cell.shape[0], dj : dj + cell.shape[1]] += 0.25 * cell
    return area
