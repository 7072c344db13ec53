"""The NAO's sagittal leg as a 2-link chain (no bodies: the plant's legs stay massless): its
inverse kinematics, in NAO's joint convention (docs/plant.md, *Joint ranges*).

NAO's leg pitch joints turn about the robot's y axis (to its left): a positive angle turns +x
toward -z. So AnklePitch > 0 points the toe down relative to the tibia, KneePitch > 0 bends the
knee, HipPitch < 0 swings the thigh forward; with the trunk upright over a flat sole,
HipPitch + KneePitch + AnklePitch = 0.
"""

from __future__ import annotations

import math

THIGH = 0.100
"""Hip to knee pitch axis (m), NAO H25 ThighLength."""

TIBIA = 0.1029
"""Knee to ankle pitch axis (m), NAO H25 TibiaLength."""


def leg_angles(dx: float, dz: float, thigh: float = THIGH,
               tibia: float = TIBIA) -> tuple[float, float, float]:
    """NAO's (AnklePitch, KneePitch, HipPitch) (rad) with the trunk upright over a flat sole,
    the hip pitch axis dx forward of and dz above the ankle pitch axis (m), the knee bent
    forward. ValueError where the leg cannot reach (straight or folded beyond its links)."""
    d2 = dx * dx + dz * dz
    d = math.sqrt(d2)
    if not abs(thigh - tibia) < d <= thigh + tibia:
        raise ValueError(f"the hip {dx:.4f} m forward of and {dz:.4f} m above the ankle is "
                         f"out of the leg's reach ({abs(thigh - tibia):.4f} to "
                         f"{thigh + tibia:.4f} m)")
    line = math.atan2(dx, dz)  # the ankle-hip line from vertical, forward positive
    gamma = math.acos(max(-1.0, min(1.0, (tibia * tibia + d2 - thigh * thigh)
                                    / (2.0 * tibia * d))))
    beta = line + gamma  # the tibia from vertical (forward positive)
    kx, kz = tibia * math.sin(beta), tibia * math.cos(beta)
    phi = math.atan2(kx - dx, dz - kz)  # the thigh, hip to knee, from vertical
    return -beta, beta + phi, -phi
