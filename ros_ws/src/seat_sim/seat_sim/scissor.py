"""Scissor-linkage kinematics of the air-spring seat suspension (paper section 3.1).

All functions are plain numpy on SI values (metres, radians, N/m, N s/m).
The derivation, and where it departs from the printed Eq. 8/11, is in docs/model.md.

Geometry (docs/model.md, Fig. 3 of the paper): two bars of length l1 + l2 cross at O;
O sits l2 from the lower pivots, so a point at O moves vertically at the lever ratio
r = l2 / (l1 + l2) of the seat top. The air spring and the damper act at the centre
cross-bar through O; bar end B slides on the base rail. The scissor angle alpha follows
the suspension height h between the lower and upper pivots: h = (l1 + l2) sin(alpha).
"""

from __future__ import annotations

import numpy as np


def lever_ratio(l1: float, l2: float) -> float:
    """Vertical velocity ratio r = l2/(l1+l2) of the cross-bar O to the seat top (Eq. 1)."""
    return l2 / (l1 + l2)


def equivalent_stiffness(K1, l1: float, l2: float):
    """k_s = K1 (l2/(l1+l2))^2: virtual work of the air spring through the lever (Eq. 8)."""
    return K1 * lever_ratio(l1, l2) ** 2


def damper_velocity_ratio(l1: float, l2: float, alpha, theta):
    """J = dl_d/dy = r sin(theta - alpha)/cos(alpha) for a damper pinned at O.

    O moves perpendicular to its bar at l2 * alpha_dot; the damper's axis is at theta
    to the base, so its length rate is l2 alpha_dot sin(theta - alpha), and
    y_dot = (l1 + l2) cos(alpha) alpha_dot (docs/model.md, Eq. M3).
    """
    return lever_ratio(l1, l2) * np.sin(theta - alpha) / np.cos(alpha)


def slider_friction_factor(mu, alpha):
    """phi = mu tan(alpha) / (1 - mu tan(alpha)): the slider friction factor of Eq. 11.

    tan(alpha) is the slider's speed per unit seat-top speed; 1/(1 - mu tan(alpha))
    is the feedback of the friction force into the joint's normal force.
    """
    t = mu * np.tan(alpha)
    if np.any(t >= 1.0):
        raise ValueError("mu*tan(alpha) >= 1: the scissor self-locks; lower mu or the seat height")
    return t / (1.0 - t)


def damper_equivalent_damping(C1, l1: float, l2: float, alpha, theta):
    """c_d = C1 J^2: the damper seen at the seat top (virtual power)."""
    return C1 * damper_velocity_ratio(l1, l2, alpha, theta) ** 2


def equivalent_damping(C1, l1: float, l2: float, alpha, theta, mu):
    """c_s of the paper's linear friction model (our consistent form of Eq. 11).

    c_s = C1 J^2 (1 + phi) = C1 J^2 / (1 - mu tan(alpha)): the slider friction is
    proportional to the joint load that the damper force creates, so it scales with c
    as in the paper (docs/model.md, Eq. M6).
    """
    return damper_equivalent_damping(C1, l1, l2, alpha, theta) * (
        1.0 + slider_friction_factor(mu, alpha)
    )
