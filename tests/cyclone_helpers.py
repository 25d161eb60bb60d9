"""Shared helpers of the cyclone tests: the reduction's own per-test means of an in-memory synthetic campaign.

Many-seed tests cannot afford to write and read a campaign per seed (~0.1 s each), so they start from
:func:`synthetic_campaign`'s (``scripts/generate_cyclone.py``) sheets and run the reduction's own functions from the
passes on: :func:`~labreduce.kinds.cyclone.reduction.pass_extents` (debris at the balance resolution excluded),
:func:`~labreduce.kinds.cyclone.reduction.summarise_conditions` (R_mean and its SE, ``mean_extent_se`` about each test's
trend, parallel lines after a wall cleaning), the reduction's resolution floor of a mean, and
:func:`~labreduce.kinds.cyclone.reduction.fit_across_conditions` with the product's default settings. What it leaves out
is the reading and validation of the workbooks (the conditions' set points are the generator's truth) and the
exclusion of passes above the fragmentation threshold R′, which the generator's extents never reach;
test_cyclone_model_selection.py::test_helper_fits_the_line_the_reduction_fits checks it against ``reduce``.
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pandas as pd

from labreduce.cli.bench import load_generator
from labreduce.fits.modelselect import SelectionPolicy
from labreduce.kinds.cyclone.reduction import (DEFAULT_SETTINGS, fit_across_conditions, mean_extent_resolution,
                                               pass_extents, summarise_conditions, unification_errors)

#: The example-data generator of raw_data/cyclone/ (scripts/generate_cyclone.py), the tests' synthetic campaigns.
GENERATOR = load_generator("cyclone")
synthetic_campaign = GENERATOR.synthetic_campaign
write_synthetic_campaign = GENERATOR.write_synthetic_campaign

ALPHA_H = DEFAULT_SETTINGS["breakability_m2_J"]
RESOLUTION_G = DEFAULT_SETTINGS["balance_resolution_g"]


def campaign_passes(camp) -> pd.DataFrame:
    """The passes of a synthetic campaign with the reduction's extents (R, R⁻, R⁺), exclusions (debris at the
    balance resolution) and wall-cleaning segments."""
    frames = []
    for sheets in camp["workbooks"].values():
        p = sheets["passes"].sort_values(["test_id", "pass_no"], kind="stable").reset_index(drop=True)
        e = pass_extents(p.m_feed_g, p.m_mother_g, p.m_debris_g, p.filter_gain_g, RESOLUTION_G)
        cleaned = p.get("wall_cleaned", pd.Series(False, index=p.index)).fillna(False).astype(bool)
        cleaned &= p["pass_no"] > 1  # cleaning before the first pass starts no new segment (as the reduction)
        frames.append(p.assign(R=e["R"], R_minus=e["R_minus"], R_plus=e["R_plus"], excluded=e["at_resolution"],
                               segment=cleaned.groupby(p["test_id"]).cumsum().astype(int)))
    return pd.concat(frames, ignore_index=True)


def campaign_summary(camp, min_passes: int = DEFAULT_SETTINGS["min_passes"]):
    """(conditions, r_floor): the reduction's condition summary of a synthetic campaign (one row per test:
    R_mean, R_mean_se, in_fits, with the truth's set points and model R) and the resolution floor of a mean."""
    passes = campaign_passes(camp)
    truth = camp["truth"]
    conds = truth[["test_id", "d_um", "gas_velocity_m_s", "solids_loading"]]
    summary, _ = summarise_conditions(passes, conds, min_passes)
    summary = summary.merge(truth.drop(columns=["d_um", "gas_velocity_m_s", "solids_loading"]), on="test_id")
    return summary, mean_extent_resolution(passes, summary, RESOLUTION_G)


def campaign_means(camp) -> SimpleNamespace:
    """Arrays of the tests in fits: R (mean over the passes), R_se, u [m/s], d_p [m], mu, and r_floor."""
    c, floor = campaign_summary(camp)
    c = c[c["in_fits"]]
    return SimpleNamespace(R=c["R_mean"].to_numpy(float), R_se=c["R_mean_se"].to_numpy(float),
                           u=c["gas_velocity_m_s"].to_numpy(float), d_p=c["d_um"].to_numpy(float) * 1e-6,
                           mu=c["solids_loading"].to_numpy(float), r_floor=floor, conditions=c)


def default_unification(camp, policy: SelectionPolicy | None = None, **settings):
    """The unification line the reduction keeps for a synthetic campaign, with the product's default estimator
    (``fit_weighting``, ``fit_errors`` of DEFAULT_SETTINGS unless given) and ``policy`` (default: the package
    default, model_selection=simplest, F-test at 0.05)."""
    st = {**DEFAULT_SETTINGS, **settings}
    summary, floor = campaign_summary(camp)
    flags: list = []
    _, _, uni = fit_across_conditions(summary, st["breakability_m2_J"], flags,
                                      policy if policy is not None else SelectionPolicy(),
                                      weighting=st["fit_weighting"],
                                      cov_type=unification_errors(st["fit_weighting"], st["fit_errors"]),
                                      r_floor=floor)
    return uni
