"""Campaign-wide ``--set`` (``labreduce run``, ``kernels export``, ``report``): each experiment kind gets the settings it
knows, so one kind's setting does not trip another that refuses unknown names; a setting no kind knows is exit 2."""
import json

import pytest

from conftest import RAW, run_cli


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    d = tmp_path_factory.mktemp("campaign")
    for kind in ("impact", "cyclone", "dem"):  # dem refuses settings it does not know
        (d / kind).symlink_to(RAW / kind, target_is_directory=True)
    return d


def test_each_kind_gets_only_its_settings():
    from labreduce import kinds

    route = kinds.route_settings({"model_selection": "full", "window_start": 0.1, "window_end": 0.2})
    assert route(kinds.get("impact")) == {"model_selection": "full"}
    assert route(kinds.get("dem")) == {"window_start": 0.1, "window_end": 0.2}
    assert route(kinds.get("psd")) == {}


def test_every_kind_declares_its_settings():
    """Without a declaration a kind would get every setting again; each reduce() accepts what it declares."""
    from labreduce import kinds

    for name, kind in kinds.discover().items():
        assert kind.known_settings(), name


def test_unknown_setting_is_refused_naming_it():
    from labreduce import kinds
    from labreduce.core.errors import InputError

    with pytest.raises(InputError) as e:
        kinds.route_settings({"modle_selection": "full"})
    assert e.value.field == "modle_selection"


def test_kernels_export_with_a_selection_setting(campaign, tmp_path, capsys):
    out = tmp_path / "k.json"
    code, stdout, err = run_cli("kernels", "export", campaign, "-o", out, "--set", "model_selection=full", "--json",
                                capsys=capsys)
    assert code == 0, err
    from labreduce import kernels as K

    ks = K.load(out)
    cyc = ks.pick("cyclone", material="F-CLC")  # the lab fit before the CFD-DEM one
    assert cyc.parameters["b_cyc"].value > 0  # the thesis form: the intercept is fitted, not dropped
    assert cyc.provenance["model_selection"]["policy"] == "full"
    code, _, err = run_cli("run", campaign, "--out", tmp_path / "run", "--set", "bogus=1", capsys=capsys)
    assert code == 2 and "bogus" in err
    assert json.loads(stdout)["n"] >= 3
