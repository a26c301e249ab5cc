"""Soak: a rotating drum for 10^6 steps, then the drum stopped and the bed left at rest.

Checks and prints: no grain lost (all inside the drum), no NaN, the worst overlap, and that at
rest the kinetic energy only decays (no energy gain). Not part of the default test suite
(tests/test_soak.py runs it under the `slow` marker).

    python benchmarks/soak.py [--grains 1000] [--steps 1000000] [--rest-steps 100000]
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np


def soak(grains: int = 1000, steps: int = 1_000_000, rest_steps: int = 100_000, seed: int = 1,
         chunk: int = 10_000) -> dict:
    from bandsim.params import RunConfig
    from bandsim.runner import prepare

    cfg = RunConfig(n_grains=grains, drum_radius=0.048, drum_length=0.08, fill_fraction=0.3,
                    mu_ss=0.3, mu_ll=0.6, seed=seed)
    system = prepare(cfg)
    system.omega_drum = cfg.omega_drum
    t0 = time.perf_counter()
    ke_rot = []
    for _ in range(steps // chunk):
        system.run(chunk)
        ke_rot.append(system.kinetic_energy())
    wall_rot = time.perf_counter() - t0
    rho = np.hypot(system.pos[:, 0], system.pos[:, 1])
    inside = bool((rho <= cfg.resolved.drum_radius).all() and (system.pos[:, 2] >= 0).all()
                  and (system.pos[:, 2] <= cfg.drum_length).all())
    finite = bool(np.isfinite(system.pos).all() and np.isfinite(system.vel).all())
    # stop the drum: the bed must come to rest, its mechanical energy never growing
    system.omega_drum = 0.0
    ke_rest, e_rest = [], []
    for _ in range(rest_steps // 1000):
        system.run(1000)
        ke_rest.append(system.kinetic_energy())
        e_rest.append(mechanical_energy(system))
    ke_rest, e_rest = np.array(ke_rest), np.array(e_rest)
    late = ke_rest[len(ke_rest) // 2:]
    return dict(
        grains=system.n, rotating_steps=steps, revolutions=steps * cfg.dt * cfg.rotation_rate,
        rest_steps=rest_steps, dt=cfg.dt, wall_s=wall_rot,
        particle_steps_per_s=system.n * steps / wall_rot, grains_inside=inside, all_finite=finite,
        worst_overlap=system.worst_overlap, ke_rotating_mean_J=float(np.mean(ke_rot)),
        ke_rest_start_J=float(ke_rest[0]), ke_rest_end_J=float(ke_rest[-1]),
        # creeping grains slip now and then (potential energy turned into motion); what must not
        # happen is energy growing back: the late maximum stays far below the starting value
        ke_rest_second_half_max_over_start=float(late.max() / ke_rest[0]),
        # what chatter would raise: the typical (median) late energy, not one slip
        ke_rest_second_half_median_over_start=float(np.median(late) / ke_rest[0]),
        ke_rest_per_grain_over_mSgRS=float(ke_rest[-1] / system.n / (cfg.mass_small * 9.81 * cfg.r_small)),
        # a dissipative bed at rest only loses energy (creep and slips turn potential energy into
        # motion that the contacts damp); chatter would inject it
        rest_energy_lost_J=float(e_rest[0] - e_rest[-1]),
        rest_energy_max_increase_J=float(np.diff(e_rest).max()) if len(e_rest) > 1 else 0.0,
    )


def mechanical_energy(system) -> float:
    """Kinetic + gravitational + elastic energy (J) at the synchronised time n: v_n = v_{n+1/2} -
    dt F_n / 2m, x_n = x_{n+1} - dt v_{n+1/2} (leapfrog's half-step velocities lead the positions)."""
    v_n = system.vel - 0.5 * system.dt * system.force * system.inv_mass[:, None]
    w_n = system.omega - 0.5 * system.dt * system.torque * system.inv_inertia[:, None]
    x = system.pos.copy()
    system.pos[:] = x - system.dt * system.vel
    pe = system.potential_energy()
    system.pos[:] = x
    return system.kinetic_energy(vel=v_n, omega=w_n) + pe


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--grains", type=int, default=1000)
    p.add_argument("--steps", type=int, default=1_000_000)
    p.add_argument("--rest-steps", type=int, default=100_000)
    args = p.parse_args(argv)
    res = soak(args.grains, args.steps, args.rest_steps)
    print(json.dumps(res, indent=2))
    ok = res["grains_inside"] and res["all_finite"] and res["ke_rest_end_J"] < res["ke_rest_start_J"]
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
