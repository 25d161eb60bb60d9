"""One way to print units and labels (issue 19): pint's pretty format, µm, rounded exponents, labels for raw
identifiers. Oracles are the strings a reader expects, written out by hand."""
import pytest

from labreduce.core.format import column_label, format_unit, label


@pytest.mark.parametrize("unit, printed", [
    ("kg/m^3", "kg/m³"), ("um", "µm"), ("µm", "µm"), ("m^3/s", "m³/s"), ("m3/s", "m³/s"), ("J/m^2", "J/m²"),
    ("m^-0.7*s^-1", "1/m⁰⋅⁷/s"), ("m^-0.6999999*s^-1", "1/m⁰⋅⁷/s"),
    ("kg*s^0.825806*m^-1.88709", "kg·s⁰⋅⁸²⁶/m¹⋅⁸⁸⁷"), ("dimensionless", "-"), ("1", "-"), ("", "-"), (None, "-"),
    ("percent", "%"), ("GPa", "GPa"), ("m/s", "m/s"),
])
def test_every_unit_prints_one_way(unit, printed):
    assert format_unit(unit) == printed


def test_the_same_unit_written_three_ways_prints_the_same():
    assert format_unit("kg/m^3") == format_unit("kg*m^-3") == format_unit("kg m^-3")
    assert format_unit("um") == format_unit("micrometer")


def test_text_pint_cannot_read_is_printed_as_written():
    assert format_unit("counts per bin") == "counts per bin"


@pytest.mark.parametrize("key, printed", [
    ("envelope_density_cv", "envelope density CV"), ("envelope_density_kg_m3", "envelope density [kg/m³]"),
    ("gas_velocity_m_s", "gas velocity [m/s]"), ("slope_m2_J", "slope [m²/J]"), ("mass_fraction", "mass fraction"),
    ("sigma_g", "sigma_g"), ("b_sp", "b_sp"), ("c_cyc", "c_cyc"), ("R_bb", "R_bb"), ("D[4,3]", "D[4,3]"), ("n", "n"), ("R_k", "R_k"),
])
def test_raw_identifiers_get_labels_and_symbols_stay(key, printed):
    assert column_label(key) == printed


def test_label_of_a_plain_word_is_the_word():
    assert label("porosity") == "porosity"
