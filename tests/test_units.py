"""Units of plant files: pint with the engineering spellings handled explicitly."""
import math

import pytest

from reactor_designer.units import NORMAL_P_PA, UnitError, to_si


@pytest.mark.parametrize("text", ["40 Nm3/h", "40 Nm^3/h", "40 Nm³/h", "40 N m3/h"])
def test_normal_cubic_metres_per_hour_are_normal_volume_per_second(text):
    assert to_si(text, "normal_flow") == pytest.approx(40 / 3600)


def test_normal_cubic_metres_per_second_and_normal_litres():
    assert to_si("2 Nm3/s", "normal_flow") == pytest.approx(2.0)
    assert to_si("60 Nl/min", "normal_flow") == pytest.approx(1e-3)


def test_normal_flow_is_not_read_as_newton_metres_in_other_fields():
    with pytest.raises(UnitError, match="normal_flow"):
        to_si("40 Nm3/h", "mass_flow")
    with pytest.raises(UnitError, match="normal volumetric flow"):
        to_si("40 Nm3/h", "velocity")


def test_actual_volume_flow_is_refused_where_a_normal_flow_is_asked():
    with pytest.raises(UnitError, match="Nm3/h"):
        to_si("40 m3/h", "normal_flow")


@pytest.mark.parametrize("text, pa", [("0.4 barg", 141325.0), ("10 kPag", 111325.0), ("1 bar(g)", 201325.0),
                                      ("0 barg", 101325.0), ("1 MPag", 1101325.0)])
def test_gauge_pressure_adds_one_standard_atmosphere(text, pa):
    assert to_si(text, "pressure") == pytest.approx(pa)


def test_psig_is_gauge_pounds_per_square_inch():
    assert to_si("5 psig", "pressure") == pytest.approx(5 * 6894.757293168 + NORMAL_P_PA)


def test_gauge_pressure_is_refused_for_non_pressures():
    with pytest.raises(UnitError, match="gauge"):
        to_si("0.4 barg", "length")


@pytest.mark.parametrize("text, kelvin", [("20 delta_degC", 20.0), ("20 K", 20.0), ("36 delta_degF", 20.0)])
def test_temperature_difference_in_kelvin_celsius_or_fahrenheit_steps(text, kelvin):
    assert to_si(text, "temperature_difference") == pytest.approx(kelvin)


def test_degC_as_a_difference_is_ambiguous_and_refused():
    with pytest.raises(UnitError, match="delta_degC"):
        to_si("20 degC", "temperature_difference")


def test_a_difference_is_refused_where_an_absolute_temperature_is_asked():
    with pytest.raises(UnitError, match="difference"):
        to_si("20 delta_degC", "temperature")


@pytest.mark.parametrize("text, kelvin", [("480 degC", 753.15), ("753 K", 753.0), ("32 degF", 273.15),
                                          ("0 degC", 273.15)])
def test_absolute_temperatures_convert_to_kelvin(text, kelvin):
    assert to_si(text, "temperature") == pytest.approx(kelvin)


@pytest.mark.parametrize("text", ["-20 K", "-300 degC", "0 K"])
def test_temperature_at_or_below_absolute_zero_is_refused(text):
    with pytest.raises(UnitError, match="absolute zero"):
        to_si(text, "temperature")


def test_tonnes_per_hour_is_a_mass_flow():
    assert to_si("82 t/h", "mass_flow") == pytest.approx(82000 / 3600)
    assert to_si("13.5 t", "mass") == pytest.approx(13500.0)


@pytest.mark.parametrize("text", ["70 um", "70 µm", "70 micrometer", "0.07 mm"])
def test_micrometres_in_any_spelling(text):
    assert to_si(text, "length") == pytest.approx(70e-6)


def test_powers_written_as_digits_are_powers():
    assert to_si("1500 kg/m3", "density") == pytest.approx(1500.0)
    assert to_si("9.81 m/s2", "acceleration") == pytest.approx(9.81)


def test_heat_capacity_in_kJ_per_kg_K():
    assert to_si("1.1 kJ/(kg*K)", "heat_capacity") == pytest.approx(1100.0)


@pytest.mark.parametrize("value", [0.5, 3, "0.5"])
def test_plain_numbers_need_a_unit(value):
    with pytest.raises(UnitError, match="needs a unit"):
        to_si(value, "velocity")


def test_wrong_dimension_names_the_expected_dimension():
    with pytest.raises(UnitError, match=r"expected a velocity.*m/s"):
        to_si("0.5 kg", "velocity")


@pytest.mark.parametrize("text", ["1.5 furlongs_per_fortnightx", "abc", "1 m/s)", "nan m", "1e400 m"])
def test_unreadable_values_raise_unit_error(text):
    with pytest.raises(UnitError):
        to_si(text, "length")


def test_angles_in_degrees_become_radians():
    assert to_si("90 deg", "angle") == pytest.approx(math.pi / 2)
