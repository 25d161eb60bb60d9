"""Figures of particle size distributions: overlaid volume densities q3* and cumulative Q3 (ISO 9276-1)."""
from __future__ import annotations

import numpy as np

from labreduce.core.errors import InputError
from labreduce.psd.distribution import PSD


def _pyplot():
    import matplotlib  # heavy optional plotting dependency, loaded only when a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # heavy: loaded only when a figure is drawn

    return plt


def overlay_figure(curves: list[tuple[str, PSD]]):
    """Overlaid q3* = ΔQ3/Δln x (left) and Q3, cumulative undersize (right), in %, of volume-basis PSDs.

    ``curves`` is ``[(label, psd), ...]``; a class starting at 0 (sieve pan) is drawn from half its upper edge.
    """
    if not curves:
        raise InputError("nothing to plot: no size distribution in the given files", expected="distributions")
    plt = _pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for label, v in curves:
        e = v.edges_um
        lo = np.where(e[:-1] > 0, e[:-1], e[1] / 2)
        a1.step(np.append(lo, e[-1]), np.append(v.log_density(), 0) * 100, where="post", label=label)
        a2.plot(np.append(lo[0], e[1:]), np.concatenate([[0], v.cumulative()]) * 100, label=label)
    for a in (a1, a2):
        a.set_xscale("log")
        a.set_xlabel("particle size x [µm]")
        a.grid(True, which="both", alpha=0.3)
    a1.set_ylabel("q3* = ΔQ3 / Δln x [%]")
    a2.set_ylabel("Q3, cumulative undersize [%]")
    a2.set_ylim(0, 100)
    if len(curves) <= 12:
        a2.legend(fontsize=7, loc="lower right")
    return fig


def curve_label(file_name: str, p: PSD) -> str:
    """The legend label of one record: file name, record number and sample name (at most 60 characters)."""
    return f"{file_name[:30]} #{p.record} {p.name}"[:60]
