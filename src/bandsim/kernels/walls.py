"""The drum: a cylinder of radius R_d about the z axis and flat end caps at z = 0 and z = l.

Walls are particles of infinite mass and radius. Each function returns the overlap (m, > 0 in
contact), the unit normal pointing from the wall into the grain, and the wall's velocity at the
contact point for a wall spinning at omega (rad/s) about +z (the caps may be held at rest:
their omega is then 0 while the cylinder turns). A grain in the corner touches the cylinder and
one cap: two independent contacts.
"""

import math

from numba import njit

from .contact import JIT

CYLINDER = 0
CAP = 1


@njit(inline="always", **JIT)
def near_walls(x, y, z, radius, drum_radius, drum_length, margin):
    """True when the grain's surface is within ``margin`` (m) of the cylinder or a cap."""
    inner = drum_radius - radius - margin
    return (x * x + y * y > inner * inner or z < radius + margin
            or z > drum_length - radius - margin)


@njit(inline="always", **JIT)
def cylinder_contact(x, y, radius, drum_radius, omega):
    rho2 = x * x + y * y
    inner = drum_radius - radius
    if rho2 <= inner * inner:  # far from the wall: skip the square root
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    rho = math.sqrt(rho2)
    delta = rho + radius - drum_radius
    inv = 1.0 / rho
    nx = -x * inv
    ny = -y * inv
    # contact point on the wall: (x, y) * R_d / rho; wall velocity omega z x p
    px = x * drum_radius * inv
    py = y * drum_radius * inv
    return delta, nx, ny, 0.0, -omega * py, omega * px


@njit(inline="always", **JIT)
def cap_contact(x, y, z, radius, drum_length, omega):
    """Contact with the nearer end cap; returns (delta, nz, wvx, wvy) with the normal along +-z.
    The wall velocity is that of the cap's point under the grain's centre."""
    if z < 0.5 * drum_length:
        delta = radius - z
        nz = 1.0
    else:
        delta = z + radius - drum_length
        nz = -1.0
    if delta <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    return delta, nz, -omega * y, omega * x
