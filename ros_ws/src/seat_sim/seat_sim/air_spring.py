"""Self-levelling air spring: K1 from pressure, effective area and volume (docs/model.md, 5).

The air spring acts at the cross-bar O, so it carries the supported weight through the
lever ratio r = l2/(l1+l2): F_a = (m1 + m2) g / r. The levelling valve sets the air mass so
that the spring carries that load at the ride height: gauge pressure p_g = F_a / A_e(h).
Around that point the gas is polytropic (p V^n constant), and the spring's stiffness is

    K1 = n (p_atm + p_g) A_e^2 / V - p_g dA_e/de                                 (M14)

with V(h) = V_ref + integral of A_e over the extension e = e_ref + r (h - h_ref). The
parameter K1 is this stiffness at the reference load (`reference_load_mass`) and height
(`reference_height`); it fixes the reference volume V_ref, so the optimizer's design variable
stays the paper's K1. `air_spring: constant` keeps K1 at every load and height (the paper's
constant-stiffness model).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

ATMOSPHERIC_PRESSURE = 101325.0  # Pa (ISO 2533 sea level)


@dataclass(frozen=True)
class AirSpringState:
    """The air spring at one load and ride height (SI)."""

    force_n: float  # static spring force F_a
    gauge_pressure_pa: float
    absolute_pressure_pa: float
    effective_area_m2: float
    volume_m3: float
    stiffness_n_per_m: float  # K1 at this load and height


def _lever(p) -> float:
    return p.l2 / (p.l1 + p.l2)


def spring_force(p, load_mass: float) -> float:
    """Static spring force [N] that holds frame + load at any ride height (virtual work)."""
    return (p.frame_mass + load_mass) * p.gravity / _lever(p)


def effective_area(p, height: float) -> float:
    """A_e [m^2] at a ride height: linear in the spring's extension r (h - h_ref)."""
    return p.air_spring_area + p.air_spring_area_gradient * _lever(p) * (
        height - p.reference_height
    )


def _volume_change(p, height: float) -> float:
    """V(h) - V_ref [m^3]: the integral of A_e over the extension."""
    de = _lever(p) * (height - p.reference_height)
    return p.air_spring_area * de + 0.5 * p.air_spring_area_gradient * de * de


def reference_volume(p, k1=None):
    """V_ref [m^3] that gives the stiffness K1 (default p.K1; an array for many designs) at
    the reference load and height (M14)."""
    k1 = p.K1 if k1 is None else np.asarray(k1, dtype=float)
    pg = spring_force(p, p.reference_load_mass) / p.air_spring_area
    denominator = k1 + pg * p.air_spring_area_gradient
    if np.any(denominator <= 0.0):
        raise ValueError(
            f"K1 = {np.min(k1):g} N/m is below the area-gradient stiffness "
            f"{-pg * p.air_spring_area_gradient:g} N/m of the air spring: no volume gives it"
        )
    return p.polytropic_index * (ATMOSPHERIC_PRESSURE + pg) * p.air_spring_area**2 / denominator


def state(p, load_mass: float | None = None, height: float | None = None) -> AirSpringState:
    """The levelled air spring carrying `load_mass` at ride height `height` (defaults: the
    seat's own load_mass and suspension_height). ValueError if no such spring exists."""
    load = p.load_mass if load_mass is None else load_mass
    h = p.suspension_height if height is None else height
    area = effective_area(p, h)
    if area <= 0.0:
        raise ValueError(f"air spring effective area is not positive at ride height {h:g} m")
    volume = reference_volume(p) + _volume_change(p, h)
    if volume <= 0.0:
        raise ValueError(f"air spring volume is not positive at ride height {h:g} m")
    force = spring_force(p, load)
    pg = force / area
    pa = ATMOSPHERIC_PRESSURE + pg
    k = p.polytropic_index * pa * area**2 / volume - pg * p.air_spring_area_gradient
    if not (k > 0.0 and math.isfinite(k)):
        raise ValueError(f"air spring stiffness is not positive at ride height {h:g} m")
    return AirSpringState(force, pg, pa, area, volume, k)


def stiffness(p, load_mass: float | None = None, height: float | None = None) -> float:
    """K1 [N/m] of the seat at a load and ride height (levelled), or K1 itself (constant)."""
    if p.air_spring == "constant":
        return float(p.K1)
    return state(p, load_mass, height).stiffness_n_per_m


def stiffness_of_designs(p, k1) -> np.ndarray:
    """The air spring stiffness at p's load and ride height for many reference stiffnesses
    `k1` (design variables K1), vectorised: what `stiffness` gives for p.replace(K1=k)."""
    k1 = np.asarray(k1, dtype=float)
    if p.air_spring == "constant":
        return k1.copy()
    h = p.suspension_height
    area = effective_area(p, h)
    volume = reference_volume(p, k1) + _volume_change(p, h)
    pg = spring_force(p, p.load_mass) / area
    return p.polytropic_index * (ATMOSPHERIC_PRESSURE + pg) * area**2 / volume - (
        pg * p.air_spring_area_gradient
    )
