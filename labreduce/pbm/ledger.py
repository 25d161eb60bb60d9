"""Named layouts of the solver's bookkeeping arrays: run accumulators, guard counters and time-series columns.

The accumulators are one float array so the compiled solver can keep them across calls (chunks); each slot has a
name here. ``AC_*`` run totals and last values, ``AI_*`` interval sums reset at every save (rates are interval
averages).
"""
from __future__ import annotations

# ---- accumulators
(AC_T, AC_LOST, AC_MAKEUP, AC_ATT_JET, AC_ATT_BB, AC_ATT_CYC, AC_STEP,
 AI_LOSS, AI_ELUT, AI_CIRC, AI_JET, AI_BB, AI_CYC, AI_CYC_FEED, AI_CYC_UNDER, AI_MAKEUP,
 AI_ELUT_S, AI_LOSS_S, AC_UMF, AC_XJET, AC_NSAVE, AC_NMAKEUP, AC_HJET, AC_HBED, AI_ELUT_D, AI_LOSS_D) = range(26)
N_AC = 26
# ---- guard counters
# FL_ENTR_CLIP also counts the classes a single quasi-steady loop pass pushed below zero (simulation.loop)
(FL_SUBSTEP, FL_ENTR_CLIP, FL_CYC_CLIP, FL_XJET_CLIP, FL_MB_UNIT, FL_MB_STEP, FL_SUBCYCLE_CAP) = range(7)
N_FL = 7
#: units named by the per-step mass-balance check (``FL_MB_UNIT``; 0 = balance held)
MB_UNITS = {1: "bed (erosion, reclassification and debris)", 2: "circulation loop (entrainment, freeboard, "
            "cyclones, recycle legs)", 3: "make-up"}
#: per-step mass-balance tolerance, relative to the reference inventory
MB_TOL = 1e-9
#: most loop sub-cycles per step of the fast scheme (work bound; more is capped and flagged)
MAX_SUBCYCLES = 1000
#: most circulation-loop passes a fast-scheme run may need (≈ 20 µs each): the loop is sub-cycled so that no class
#: meets the freeboard more than once per pass, i.e. t_end × max K*A / M_bed passes, ∝ 1/inventory
MAX_LOOP_PASSES = 2e6
# ---- time-series columns
SERIES_COLUMNS = ["t_s", "m_bed_kg", "m_freeboard_kg", "m_cyclone_kg", "m_recycle_kg", "loss_rate_kg_s",
                  "elutriation_rate_kg_s", "circulation_rate_kg_s", "attrition_jet_kg_s", "attrition_bb_kg_s",
                  "attrition_cyclone_kg_s", "cyclone_efficiency", "makeup_kg", "bed_d32_um", "bed_d43_um",
                  "elutriate_d32_um", "loss_d32_um", "u_mf_m_s", "X_jet", "mass_lost_cum_kg",
                  "elutriate_d43_um", "loss_d43_um"]
N_SERIES = len(SERIES_COLUMNS)
#: class mass [kg] below which a class is treated as empty for rates (avoids underflow in Σ m d; such a class
#: keeps its mass, it only stops eroding)
M_FLOOR = 1e-200
