"""One binary impact, or one impact on a flat wall, without gravity: the contact law verified alone.

Runs the engine's own kernels on a two-grain (or one-grain) scene and compares with the analytical
linear spring-dashpot solution (clipped at zero, as the engine's law) and, for oblique wall impacts,
with the impulse solution of the paper's friction law (Walton's / Chung & Ooi's benchmark form):
tangential impulse J_t = -sign(s0) min(mu J_n, m_t |s0|), with J_n = m (1 + e) v_n,
s0 = v_t - R w the initial sliding velocity and m_t = (1/m + R^2/I)^-1 = 2m/7.
"""

from __future__ import annotations

import math

import numpy as np

from .params import SPECIES_LARGE, SPECIES_SMALL, RunConfig
from .system import System

_SPECIES = {"S": SPECIES_SMALL, "L": SPECIES_LARGE}
SCENE_RADIUS = 0.1  # m: the drum used as a box; grains meet far from the cylinder wall
SCENE_LENGTH = 0.2


def collide(pair: str = "SS", speed: float = 0.5, angle_deg: float = 0.0, spin: float = 0.0,
            dt_fraction: float | None = None, config: RunConfig | None = None) -> dict:
    """Simulate one impact; ``speed`` (m/s) is the relative approach speed, ``angle_deg`` the angle
    between the velocity and the wall normal, ``spin`` (rad/s) about the axis that couples to the
    tangential motion. Returns a JSON-ready dict of measured and expected values."""
    cfg = config or RunConfig()
    if dt_fraction is not None:
        cfg = cfg.replace(dt_fraction=dt_fraction)
    pair = pair.upper()
    if pair not in ("SS", "SL", "LL", "SW", "LW"):
        raise ValueError(f"pair = {pair!r}; allowed: SS, SL, LL, SW, LW")
    if not speed > 0:
        raise ValueError(f"speed = {speed!r}; allowed: > 0 m/s")
    if not 0 <= angle_deg < 90:
        raise ValueError(f"angle = {angle_deg!r}; allowed: 0 <= angle < 90 degrees")
    wall = pair[1] == "W"
    if not wall and (angle_deg or spin):
        raise ValueError("--angle and --spin apply to wall impacts (pair SW or LW)")
    table = cfg.pair_table()[pair]
    dt = cfg.dt
    radii = {"S": cfg.r_small, "L": cfg.resolved.r_large}
    theta = math.radians(angle_deg)
    vn, vt = speed * math.cos(theta), speed * math.sin(theta)
    ri = radii[pair[0]]
    gap = 3.37 * vn * dt  # contact begins between two steps, as it would in a drum

    if wall:
        pos = [[0.0, 0.0, ri + gap]]
        vel = [[vt, 0.0, -vn]]
        omg = [[0.0, spin, 0.0]]
        radius, species = [ri], [_SPECIES[pair[0]]]
    else:
        rj = radii[pair[1]]
        z0 = 0.5 * SCENE_LENGTH
        mi, mj = cfg.density * ri**3, cfg.density * rj**3
        # velocities in the centre-of-mass frame
        pos = [[0.0, 0.0, z0], [0.0, 0.0, z0 + ri + rj + gap]]
        vel = [[0.0, 0.0, vn * mj / (mi + mj)], [0.0, 0.0, -vn * mi / (mi + mj)]]
        omg = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
        radius, species = [ri, rj], [_SPECIES[pair[0]], _SPECIES[pair[1]]]

    system = System(cfg, np.array(pos), radius, species, drum_radius=SCENE_RADIUS,
                    drum_length=SCENE_LENGTH, gravity=(0.0, 0.0, 0.0), threads=1,
                    max_overlap=0.99, vel=np.array(vel), omega=np.array(omg))

    def overlap():
        p = system.by_id(system.pos)
        if wall:
            return ri - p[0, 2]
        return ri + radius[1] - float(np.linalg.norm(p[1] - p[0]))

    def normal_speed():
        v = system.by_id(system.vel)
        return v[0, 2] if wall else v[1, 2] - v[0, 2]  # > 0: separating (grain 0 is below)

    t_start = t_end = None
    prev, max_delta = overlap(), 0.0
    limit = int(20 * table["t_c"] / dt) + 100
    for _ in range(limit):
        system.run(1)
        d = overlap()
        max_delta = max(max_delta, d)
        if t_start is None and d > 0:
            t_start = system.time - dt * d / (d - prev)  # linear interpolation of the crossing
        elif t_start is not None and d <= 0:
            t_end = system.time - dt * d / (d - prev)
            break
        prev = d
    if t_end is None:
        raise RuntimeError("the grains did not separate")
    # the velocities are now those of free flight
    vn_after = normal_speed()
    e_measured = abs(vn_after) / vn if wall else vn_after / vn

    out = dict(
        pair=pair, speed=speed, angle_deg=angle_deg, spin=spin, dt_fraction=cfg.dt_fraction, dt=dt,
        e_measured=e_measured, e_expected=table["e_clipped"], e_unclipped=table["e"],
        contact_time=t_end - t_start, contact_time_expected=table["t_c_clipped"],
        max_overlap_ratio=max_delta / min(radius),
        max_overlap_expected=_max_overlap(table, vn) / min(radius),
    )
    if wall:
        m = cfg.density * 4.0 / 3.0 * math.pi * ri**3
        inertia = 0.4 * m * ri**2
        m_t = 1.0 / (1.0 / m + ri**2 / inertia)
        s0 = vt - ri * spin
        j_n = m * (1.0 + table["e_clipped"]) * vn
        j_t = -math.copysign(min(table["mu"] * j_n, m_t * abs(s0)), s0) if s0 else 0.0
        v = system.by_id(system.vel)[0]
        w = system.by_id(system.omega)[0]
        out.update(
            tangential_velocity=float(v[0]),
            tangential_velocity_expected=vt + j_t / m,
            spin_after=float(w[1]),
            spin_expected=spin - ri * j_t / inertia,
            regime="sliding" if table["mu"] * j_n < m_t * abs(s0) else "rolling",
            mu=table["mu"],
        )
    else:  # head-on: no tangential motion may appear
        v = system.by_id(system.vel)
        w = system.by_id(system.omega)
        out.update(
            tangential_velocity=float(np.hypot(*(v[1, :2] - v[0, :2]))),
            tangential_velocity_expected=0.0,
            spin_after=float(np.linalg.norm(w[0])),
            spin_expected=0.0,
            regime="head-on",
            mu=table["mu"],
        )
    return {k: (float(v) if isinstance(v, (np.floating, float)) else v) for k, v in out.items()}


def _max_overlap(table: dict, vn: float) -> float:
    """Largest overlap of the damped oscillator d(t) = (v/wd) exp(-z w0 t) sin(wd t) (m)."""
    w0, z = table["omega0"], table["zeta"]
    wd = w0 * math.sqrt(1 - z * z)
    t = math.atan2(wd, z * w0) / wd
    return vn / wd * math.exp(-z * w0 * t) * math.sin(wd * t)
