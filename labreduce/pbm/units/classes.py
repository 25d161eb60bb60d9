"""Size-class helpers shared by the units: the size grid record, the tracked size and reclassification (Eq 6-18)."""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit


class SizeGrid(NamedTuple):
    """The class grid and the debris PSD on it (fixed for a run).

    edges3 : class edges cubed [m³]; mid : class midpoints [m]; cdf1, cdf2 : the two beta CDFs of the debris PSD
    at the edges (Eq 6-60, normalised to 1 at the last edge); n_debris : classes that can receive debris (up to the
    first edge where both CDFs reach 1); renormalise : divide the debris mixture by its area (CDFs not normalised
    to 1, ``model.debris_beta_norm = "factorial"``).
    """

    edges3: np.ndarray
    mid: np.ndarray
    cdf1: np.ndarray
    cdf2: np.ndarray
    n_debris: int
    renormalise: bool


def size_grid(edges: np.ndarray, cdf1: np.ndarray, cdf2: np.ndarray, renormalise: bool = False) -> SizeGrid:
    """Build the :class:`SizeGrid` of class edges [m] and the debris CDFs at those edges."""
    n = len(edges) - 1
    n_de = n
    for j in range(n):
        if cdf1[j] >= cdf1[-1] and cdf2[j] >= cdf2[-1]:
            n_de = j
            break
    return SizeGrid(edges ** 3, 0.5 * (edges[1:] + edges[:-1]), cdf1, cdf2, int(n_de), bool(renormalise))


@njit(cache=True)
def cbrt_pos(x):
    """x^(1/3) for x > 0, else 0 (tracked size d = (m/n)^(1/3) of a class)."""
    return np.cbrt(x) if x > 0.0 else 0.0


@njit(cache=True)
def class_of(d3, i, edges3):
    """Class index of a particle of size³ ``d3`` that was in class i and can only have shrunk (Eq 6-18)."""
    j = i
    while j > 0 and d3 < edges3[j]:
        j -= 1
    return j
