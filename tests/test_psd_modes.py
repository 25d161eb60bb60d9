"""Mode detection reports modes, not noise: peaks of the smoothed log-density kept by their topographic
prominence (labreduce.psd.stats.MODE_PROMINENCE, MODE_SMOOTHING; docs/psd.md)."""
import numpy as np
import pytest

from labreduce.psd import stats as S
from labreduce.psd.distribution import PSD
from labreduce.psd.samples import volume_basis
from labreduce.readers.psd import read_psd
from tests import psd_layouts as L
from tests.conftest import need_shared


def test_counting_noise_is_not_a_mode():
    # a Coulter-like number histogram: 400 bins, two populations (1.5 and 3 µm), Poisson counts
    rng = np.random.default_rng(3)
    edges = L.geometric_grid(0.6, 10.0, 400)
    d = np.concatenate([rng.lognormal(np.log(1.5), 0.08, 20000), rng.lognormal(np.log(3.0), 0.08, 8000)])
    counts = np.histogram(d, bins=edges)[0].astype(float)
    p = PSD(edges, counts / counts.sum(), "q0")
    raw = S.modes(p, min_prominence=0.0, smoothing=0.0)
    m = S.modes(p)
    assert len(raw) > 10  # every local maximum of the noisy histogram
    assert len(m) == 2 and m[0] == pytest.approx(1.5, rel=0.05) and m[1] == pytest.approx(3.0, rel=0.05)


@pytest.mark.parametrize("w2, expected", [(0.02, 1), (0.5, 2)])
def test_prominence_threshold_decides_a_shoulder(w2, expected):
    edges = L.geometric_grid(1.0, 1000.0, 120)
    p = PSD(edges, L.bimodal_fractions(edges, 20.0, 0.3, 200.0, 0.3, w2))
    assert len(S.modes(p)) == expected


def test_default_mode_is_the_centre_of_the_highest_class():
    edges = L.geometric_grid(1.0, 1000.0, 50)
    f = L.lognormal_fractions(edges, 31.0, 0.5)
    p = PSD(edges, f)
    k = int(np.argmax(f / np.diff(np.log(edges))))
    assert S.modes(p)[0] == pytest.approx(np.sqrt(edges[k] * edges[k + 1]))


@need_shared
def test_real_exports_have_few_modes(shared_data):
    d = shared_data / "psd_exports"
    cam = read_psd(d / "SKLEC-LAOLee__GS-Package__1_xc_min.xle").distributions("q3")[0]
    assert len(S.modes(cam)) == 1 and len(S.modes(cam, min_prominence=0, smoothing=0)) >= 6
    m3 = volume_basis(read_psd(d / "JessCG__MS3__Silikers_test_30_2012-06-14.#M3.CSV").distributions("q0")[0])
    assert len(S.modes(m3)) <= 3 and len(S.modes(m3, min_prominence=0, smoothing=0)) > 40
    m4 = read_psd(d / "DarioMiroli__Multisizer_Analyser__BEADS_1.54um_Diameter_PBS_05.#m4.XLS")
    rep = m4.records[0]["reported"]
    assert S.modes(m4.distributions()[0])[0] == pytest.approx(rep["mode_um"], rel=0.01)  # the printed mode
