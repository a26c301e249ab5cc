"""Single-contact check of the LAMMPS deck (in.drum.template) against bandsim's pair table.

    python benchmarks/lammps/contact_check.py [--divisions 3000] [--speed 0.5] [--json FILE]

The deck under test is the drum deck itself (same pair_coeff lines, same two wall fixes on the
same region), with gravity and rotation set to zero and one or two grains in it:

- head-on impacts, for SS, SL, LL pairs and for S and L grains on the cylinder and on an end
  cap: restitution e = |v_n after| / |v_n before| and the contact time (from the first to the
  last step of overlap, the gap interpolated linearly between steps), at dt = t_c / divisions;
- the viscous branch of the tangential force, for every pair type and wall: two grains (or a
  grain and a wall) in contact with a small fixed overlap and a small sliding velocity u0 (10 %
  of the Coulomb limit), so that |F_t| = gamma_t |u|; the sliding velocity then decays as
  exp(-lambda t) with lambda = gamma_t / m_t, 1/m_t = 1/m_i + 1/m_j + R_i a_i/I_i + R_j a_j/I_j
  for solid spheres (a wall has infinite mass). This checks x = gamma_t / eta_n per pair.
  a is the torque's lever arm: pair granular takes a = R - delta/2 (the contact point halfway
  into the overlap), wall/gran/region and bandsim take a = R; the expected rate uses LAMMPS's
  arm, and the overlap here (0.1 % of R) makes the difference 4e-4 at most anyway.

Expected values: RunConfig.pair_table(). The impacts run twice: with `limit_damping` (the
deck's default: the normal force clipped at zero, as bandsim does) against the table's clipped
e and t_c, and without it (LAMMPS's default: the dashpot may pull at the end of a contact)
against the unclipped ones. The two differ by 0.03 % in e for pairs, 0.11 % for walls.
Tolerance: 0.1 %.

With --bed FILE (a bed saved by lmpdrum.save_bed), the drum start check instead: both codes
start from that settled bed with the drum turning and run --start-steps steps of a small dt
(--start-dt, default 1e-7 s, where bandsim's implicit and LAMMPS's explicit friction agree);
the change of every grain's velocity and spin must agree between the codes to START_TOLERANCE
(sum over grains of |dv_bandsim - dv_lammps| / sum of |dv_lammps|). It checks the whole drum:
geometry, caps, gravity, the sense and speed of the rotation, the wall and pair constants.

Exit status 0 when every quantity is within the tolerance, 1 otherwise.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import lmpdrum  # noqa: E402

TOLERANCE = 1e-3
START_TOLERANCE = 1e-2
SMALL, LARGE = 0, 1


def _bed(pos, vel, species, cfg):
    pos = np.atleast_2d(np.asarray(pos, float))
    species = np.asarray(species, dtype=np.int64)
    radius = np.where(species == SMALL, cfg.r_small, cfg.resolved.r_large).astype(float)
    return dict(pos=pos, vel=np.atleast_2d(np.asarray(vel, float)), omega=np.zeros_like(pos),
                radius=radius, species=species)


def _thermo(var_lines: list[str], columns: str, steps: int, every: int) -> str:
    return "\n".join(var_lines + [
        f"thermo_style    custom step time {columns}",
        "thermo_modify   norm no flush yes format float %.17g",
        f"thermo          {int(every)}",
        f"run             {int(steps)}",
    ]) + "\n"


def _run(cfg, bed, output, dt, workdir, name, limit_damping=True):
    data = lmpdrum.write_data(Path(workdir) / f"{name}.data", bed, cfg, title=f"contact check {name}")
    deck = lmpdrum.render_deck(cfg, data.name, output, dt=dt, rotation_rate=0.0, gravity=0.0,
                               limit_damping=limit_damping)
    log = lmpdrum.run_lammps(deck, workdir, name)
    return lmpdrum.thermo_rows(log)


def _crossings(t, gap):
    """Times (s) where the gap first goes below 0 and then first returns to >= 0 (linear interpolation)."""
    inside = np.flatnonzero(gap < 0)
    if inside.size == 0:
        raise RuntimeError("no contact happened")
    a = inside[0]
    after = np.flatnonzero(gap[a:] >= 0)
    if after.size == 0:
        raise RuntimeError("the contact did not end within the run")
    b = a + after[0]
    t_in = t[a - 1] + gap[a - 1] / (gap[a - 1] - gap[a]) * (t[a] - t[a - 1])
    t_out = t[b - 1] + gap[b - 1] / (gap[b - 1] - gap[b]) * (t[b] - t[b - 1])
    return t_in, t_out


def impact_cases(cfg, speed):
    """(name, pair type, bed, gap variable, normal-velocity variable, sign of v_n after)."""
    rs, rl, rd, half = cfg.r_small, cfg.resolved.r_large, cfg.resolved.drum_radius, 0.5 * cfg.drum_length
    table = cfg.pair_table()
    cases = []
    for pair, (sa, sb) in (("SS", (SMALL, SMALL)), ("SL", (SMALL, LARGE)), ("LL", (LARGE, LARGE))):
        ra, rb = (rs if sa == SMALL else rl), (rs if sb == SMALL else rl)
        g0 = 0.05 * speed * table[pair]["t_c"]
        bed = _bed([[-ra - g0 / 2, 0, half], [rb + g0 / 2, 0, half]],
                   [[speed / 2, 0, 0], [-speed / 2, 0, 0]], [sa, sb], cfg)
        gap = f"sqrt((x[2]-x[1])^2+(y[2]-y[1])^2+(z[2]-z[1])^2)-{ra + rb:.17g}"
        cases.append((f"{pair} pair", pair, bed, gap, "vx[2]-vx[1]", g0))
    for pair, sp in (("SW", SMALL), ("LW", LARGE)):
        r = rs if sp == SMALL else rl
        g0 = 0.05 * speed * table[pair]["t_c"]
        bed = _bed([[rd - r - g0, 0, half]], [[speed, 0, 0]], [sp], cfg)
        cases.append((f"{pair} cylinder", pair, bed, f"{rd:.17g}-sqrt(x[1]^2+y[1]^2)-{r:.17g}", "-vx[1]", g0))
        bed = _bed([[0, 0, r + g0]], [[0, 0, -speed]], [sp], cfg)
        cases.append((f"{pair} cap", pair, bed, f"z[1]-{r:.17g}", "vz[1]", g0))
    return cases


def check_impacts(cfg, speed, divisions, workdir, limit_damping=True) -> list[dict]:
    table = cfg.pair_table()
    law = "clipped" if limit_damping else "unclipped"
    suffix = "_clipped" if limit_damping else ""
    rows = []
    for name, pair, bed, gap, vn, g0 in impact_cases(cfg, speed):
        ref = table[pair]
        dt = ref["t_c"] / divisions
        steps = int(math.ceil((g0 / speed + 1.3 * ref["t_c"]) / dt))
        out = _thermo([f"variable gap equal {gap}", f"variable vn equal {vn}"], "v_gap v_vn", steps, 1)
        th = _run(cfg, bed, out, dt, workdir, name.replace(" ", "_") + f"_impact_{law}", limit_damping)
        t = np.array([r["Time"] for r in th])
        g = np.array([r["v_gap"] for r in th])
        v = np.array([r["v_vn"] for r in th])
        t_in, t_out = _crossings(t, g)
        e = v[-1] / -v[0]
        for q, measured, key in (("e", e, "e"), ("t_c (s)", t_out - t_in, "t_c")):
            expected = ref[key + suffix]
            rows.append(dict(case=name, pair=pair, normal_force=law, quantity=q, lammps=measured,
                             expected=expected, rel_error=measured / expected - 1, dt=dt))
    return rows


def decay_cases(cfg):
    """(name, pair, bed, sliding-velocity variable, 1/m_t (1/kg) with LAMMPS's lever arms)."""
    rs, rl, rd, half = cfg.r_small, cfg.resolved.r_large, cfg.resolved.drum_radius, 0.5 * cfg.drum_length
    table = cfg.pair_table()
    ms, ml = cfg.mass_small, cfg.mass_large
    cases = []
    for pair, (sa, sb) in (("SS", (SMALL, SMALL)), ("SL", (SMALL, LARGE)), ("LL", (LARGE, LARGE))):
        ra, rb = (rs if sa == SMALL else rl), (rs if sb == SMALL else rl)
        ma, mb = (ms if sa == SMALL else ml), (ms if sb == SMALL else ml)
        d0 = 0.001 * min(ra, rb)
        u0 = 0.1 * table[pair]["mu"] * table[pair]["k"] * d0 / cfg.gamma_t
        bed = _bed([[-ra + d0 / 2, 0, half], [rb - d0 / 2, 0, half]],
                   [[0, u0 / 2, 0], [0, -u0 / 2, 0]], [sa, sb], cfg)
        # surface velocity of grain 1 minus that of grain 2 at the contact point, along y
        u = f"vy[1]-vy[2]+{ra:.17g}*c_w[1][3]+{rb:.17g}*c_w[2][3]"
        inv_mt = sum(1 / m + r * (r - d0 / 2) / (0.4 * m * r * r) for r, m in ((ra, ma), (rb, mb)))
        cases.append((f"{pair} pair", pair, bed, u, inv_mt))
    for pair, sp in (("SW", SMALL), ("LW", LARGE)):
        r, m = (rs, ms) if sp == SMALL else (rl, ml)
        d0 = 0.001 * r
        u0 = 0.1 * table[pair]["mu"] * table[pair]["k"] * d0 / cfg.gamma_t
        bed = _bed([[rd - r + d0, 0, half]], [[0, 0, u0]], [sp], cfg)
        cases.append((f"{pair} cylinder", pair, bed, f"vz[1]-{r:.17g}*c_w[1][2]", 3.5 / m))
        bed = _bed([[0, 0, r - d0]], [[u0, 0, 0]], [sp], cfg)
        cases.append((f"{pair} cap", pair, bed, f"vx[1]-{r:.17g}*c_w[1][2]", 3.5 / m))
    return cases


def check_decays(cfg, workdir, lam_dt=1e-4, span=5.0) -> list[dict]:
    rows = []
    for name, pair, bed, u, inv_mt in decay_cases(cfg):
        lam = cfg.gamma_t * inv_mt  # 1/s
        dt = lam_dt / lam
        steps = int(span / lam_dt)
        out = _thermo(["compute w all property/atom omegax omegay omegaz", f"variable u equal {u}"],
                      "v_u", steps, max(1, steps // 1000))
        th = _run(cfg, bed, out, dt, workdir, name.replace(" ", "_") + "_decay")
        t = np.array([r["Time"] for r in th])
        uu = np.abs(np.array([r["v_u"] for r in th]))
        ok = uu > 1e-3 * uu[0]
        rate = -np.polyfit(t[ok], np.log(uu[ok]), 1)[0]
        rows.append(dict(case=name, pair=pair, normal_force="clipped", quantity="gamma_t (kg/s)",
                         lammps=rate / inv_mt, expected=cfg.gamma_t, rel_error=rate / lam - 1, dt=dt))
    return rows


def contact_check(cfg=None, speed=0.5, divisions=3000, workdir="results/lammps/contact_check") -> list[dict]:
    """Every single-contact check; rows with the LAMMPS value, the expected one and the error."""
    from bandsim.params import RunConfig

    cfg = cfg or RunConfig()
    workdir = Path(workdir)
    return (check_impacts(cfg, speed, divisions, workdir, limit_damping=True)
            + check_impacts(cfg, speed, divisions, workdir, limit_damping=False)
            + check_decays(cfg, workdir))


def start_check(bed: dict, cfg, workdir, dt: float = 1e-7, steps: int = 1000) -> dict:
    """Both codes from the same bed, the drum turning, ``steps`` steps of ``dt`` (s): the
    per-grain change of velocity and spin, compared (see the module doc)."""
    from bandsim.system import System

    cfg = cfg.replace(dt_fraction=cfg.collision_time / dt, threads=1)
    system = System(cfg, bed["pos"], bed["radius"], bed["species"],
                    vel=bed["vel"], omega=bed["omega"])
    system.omega_drum = cfg.omega_drum
    system.run(steps)
    dv_b = system.by_id(system.vel) - bed["vel"]
    dw_b = system.by_id(system.omega) - bed["omega"]
    workdir = Path(workdir)
    data = lmpdrum.write_data(workdir / "start.data", bed, cfg, title="drum start check")
    deck = lmpdrum.render_deck(cfg, data.name, lmpdrum.dump_output(steps, steps, "start.dump"))
    lmpdrum.run_lammps(deck, workdir, "start_check")
    frames = list(lmpdrum.read_dump(workdir / "start.dump", len(bed["radius"])))
    (workdir / "start.dump").unlink()
    last = frames[-1][1]
    dv_l = last[:, 5:8] - bed["vel"]
    dw_l = last[:, 8:11] - bed["omega"]
    rho = np.hypot(bed["pos"][:, 0], bed["pos"][:, 1]) + bed["radius"]
    wall = rho > cfg.resolved.drum_radius - 0.05 * cfg.r_small  # grains touching the cylinder

    def rel(a, b):
        return float(np.linalg.norm(a - b, axis=1).sum() / np.linalg.norm(b, axis=1).sum())

    out = dict(dt=dt, steps=steps, n_grains=len(bed["radius"]),
               velocity_rel_difference=rel(dv_b, dv_l), spin_rel_difference=rel(dw_b, dw_l),
               wall_grains=int(wall.sum()),
               wall_mean_dv_bandsim=dv_b[wall].mean(axis=0).tolist() if wall.any() else None,
               wall_mean_dv_lammps=dv_l[wall].mean(axis=0).tolist() if wall.any() else None,
               tolerance=START_TOLERANCE)
    out["passed"] = bool(max(out["velocity_rel_difference"], out["spin_rel_difference"]) <= START_TOLERANCE)
    return out


def print_start(r, out=print):
    out(f"drum start check ({r['n_grains']} grains, {r['steps']} steps of {r['dt']:.3g} s, turning): "
        f"velocity changes differ by {r['velocity_rel_difference']:.2e}, spin changes by "
        f"{r['spin_rel_difference']:.2e} (tolerance {r['tolerance']:.0e}): "
        f"{'PASS' if r['passed'] else 'FAIL'}")
    if r["wall_mean_dv_bandsim"] is not None:
        b, lm = r["wall_mean_dv_bandsim"], r["wall_mean_dv_lammps"]
        out(f"  mean dv of the {r['wall_grains']} grains on the cylinder (m/s): bandsim "
            f"({b[0]:.4g}, {b[1]:.4g}, {b[2]:.4g}), LAMMPS ({lm[0]:.4g}, {lm[1]:.4g}, {lm[2]:.4g})")


def print_table(rows, out=print):
    out(f"{'case':<14} {'normal force':<12} {'quantity':<15} {'LAMMPS':>13} {'expected':>13} "
        f"{'rel. error':>11}")
    for r in rows:
        out(f"{r['case']:<14} {r['normal_force']:<12} {r['quantity']:<15} {r['lammps']:>13.7g} "
            f"{r['expected']:>13.7g} {r['rel_error']:>+11.2e}")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--speed", type=float, default=0.5, help="impact speed (m/s), default 0.5")
    p.add_argument("--divisions", type=int, default=3000, help="steps per collision time, default 3000")
    p.add_argument("--workdir", default="results/lammps/contact_check")
    p.add_argument("--json", help="also write the rows to this JSON file")
    p.add_argument("--bed", help="run the drum start check on this bed (.npz of lmpdrum.save_bed)")
    p.add_argument("--start-dt", type=float, default=1e-7, help="s (default 1e-7)")
    p.add_argument("--start-steps", type=int, default=1000, help="default 1000")
    args = p.parse_args(argv)
    if args.bed:
        from bandsim.params import RunConfig

        if not (args.start_dt > 0 and args.start_steps >= 1):
            print("error: --start-dt must be > 0 and --start-steps >= 1", file=sys.stderr)
            return 2
        lmpdrum.ensure_lammps()
        bed, cfg_dict, _ = lmpdrum.load_bed(args.bed)
        r = start_check(bed, RunConfig.from_dict(cfg_dict), args.workdir, args.start_dt, args.start_steps)
        print_start(r)
        if args.json:
            lmpdrum.atomic_json(args.json, r)
        return 0 if r["passed"] else 1
    if args.speed <= 0 or args.divisions < 10:
        print(f"error: --speed = {args.speed} must be > 0 and --divisions = {args.divisions} >= 10",
              file=sys.stderr)
        return 2
    info = lmpdrum.ensure_lammps()
    print(f"LAMMPS {info['version']} ({info['lmp']}); tolerance {TOLERANCE:.1%}")
    rows = contact_check(speed=args.speed, divisions=args.divisions, workdir=args.workdir)
    print_table(rows)
    worst = max(abs(r["rel_error"]) for r in rows)
    passed = bool(worst <= TOLERANCE)
    print(f"largest relative error {worst:.2e}: {'PASS' if passed else 'FAIL'}")
    if args.json:
        lmpdrum.atomic_json(args.json, dict(lammps=info, tolerance=TOLERANCE, passed=passed, rows=rows))
    return 0 if passed else 1


if __name__ == "__main__":
    sys.exit(main())
