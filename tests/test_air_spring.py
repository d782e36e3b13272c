"""Self-levelling air spring: K1 from pressure, area and volume (polytropic gas)."""

import math

import pytest

from seat_sim import air_spring, model
from seat_sim.params import SeatParams

pytestmark = pytest.mark.unit


@pytest.fixture(scope="module")
def seat():
    return SeatParams()


def test_k1_is_the_stiffness_at_the_reference_load_and_height(seat):
    ref = seat.replace(load_mass=seat.reference_load_mass, suspension_height=seat.reference_height)
    assert air_spring.stiffness(ref) == pytest.approx(seat.K1, rel=1e-12)
    assert model.suspension_coefficients(ref)[0] == pytest.approx(seat.K1 * 0.25, rel=1e-12)


def test_stiffness_is_the_polytropic_force_gradient(seat):
    """-dF/de of F = (p V^n / V(e)^n - p_atm) A(e) at a fixed air mass equals K1 (M14)."""
    p = seat.replace(load_mass=80.0, suspension_height=0.23)
    st = air_spring.state(p)
    r = p.l2 / (p.l1 + p.l2)

    def force(de):  # spring extension de from the levelled state
        h = p.suspension_height + de / r
        v = st.volume_m3 + (
            air_spring._volume_change(p, h) - air_spring._volume_change(p, p.suspension_height)
        )
        pa = st.absolute_pressure_pa * (st.volume_m3 / v) ** p.polytropic_index
        return (pa - air_spring.ATMOSPHERIC_PRESSURE) * air_spring.effective_area(p, h)

    d = 1e-6
    assert force(0.0) == pytest.approx(st.force_n, rel=1e-9)
    assert -(force(d) - force(-d)) / (2 * d) == pytest.approx(st.stiffness_n_per_m, rel=1e-6)


def test_levelling_keeps_the_natural_frequency_nearly_constant(seat):
    """Pressure follows the load, so K1 rises with the occupant: light and heavy ISO 7096
    occupants see nearly the same suspension frequency, unlike a constant K1."""
    light, heavy = seat.replace(load_mass=55.0), seat.replace(load_mass=98.0)
    pl, ph = air_spring.state(light), air_spring.state(heavy)
    assert ph.gauge_pressure_pa / pl.gauge_pressure_pa == pytest.approx(
        (seat.frame_mass + 98.0) / (seat.frame_mass + 55.0)
    )
    assert ph.stiffness_n_per_m > pl.stiffness_n_per_m > seat.K1  # reference: 50 kg

    def f_n(p):
        return math.sqrt(air_spring.stiffness(p) / (p.frame_mass + p.load_mass))

    levelled = f_n(heavy) / f_n(light)
    constant = f_n(heavy.replace(air_spring="constant")) / f_n(light.replace(air_spring="constant"))
    assert abs(levelled - 1) < abs(constant - 1) / 2


def test_ride_height_changes_pressure_volume_and_stiffness(seat):
    low, high = seat.replace(suspension_height=0.17), seat.replace(suspension_height=0.26)
    sl, sh = air_spring.state(low), air_spring.state(high)
    assert sh.volume_m3 > sl.volume_m3
    assert sh.effective_area_m2 < sl.effective_area_m2  # convoluted bellows
    assert sh.gauge_pressure_pa > sl.gauge_pressure_pa  # the paper's three pressures
    flat = seat.replace(air_spring_area_gradient=0.0)
    assert air_spring.state(flat.replace(suspension_height=0.26)).gauge_pressure_pa == (
        pytest.approx(air_spring.state(flat.replace(suspension_height=0.17)).gauge_pressure_pa)
    )
    assert air_spring.stiffness(flat.replace(suspension_height=0.26)) < air_spring.stiffness(
        flat.replace(suspension_height=0.17)
    )


def test_impossible_springs_are_refused():
    with pytest.raises(ValueError, match="area-gradient stiffness"):
        SeatParams(K1=2000.0, air_spring_area_gradient=-0.05)
    with pytest.raises(ValueError, match="air_spring"):
        SeatParams(air_spring="magic")
    assert SeatParams(K1=2000.0, air_spring_area_gradient=-0.05, air_spring="constant").K1 == 2000
