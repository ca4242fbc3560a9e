#!/usr/bin/env python3
"""Elementary parity cases run in LIGGGHTS-PUBLIC 3.8 (Debian's `liggghts`), stored as small CSVs that the
default test suite (tests/liggghts_elementary.rs) compares Repose's LIGGGHTS variant with.

    python3 bench/liggghts-parity/elementary.py [--keep DIR]

Each case is a tiny deck written to a temporary folder and run with the same material block as the lift deck
(`repose export liggghts`: hertz, tangential history, rolling_friction cdt), at the paper's coal (G = 2e8 Pa)
and at the demo preset's soft coal (G = 2e6 Pa). The history of every body (the mean of its spheres' centres,
that point's velocity and the body's angular velocity, fitted to the spheres' velocities) and the
force on body 1 are written every `every` steps to tests/data/liggghts-elementary/<case>-<coal>.csv, and
each case's set-up (what the Rust test builds) to <case>-<coal>.json.
"""
import json, math, os, subprocess, sys, tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
OUT = os.path.join(REPO, "tests", "data", "liggghts-elementary")

COALS = {"stiff": 2e8, "soft": 2e6}
STEEL_G = 8e8
NU_COAL, NU_STEEL = 0.3, 0.29
RHO_COAL = 1500.0
E_CC, E_CS, MU_CC, MU_CS, MUR_CC, MUR_CS = 0.64, 0.65, 0.53, 0.38, 0.048, 0.03
CYL_R = 0.065
# The lift deck's cylinder mesh (src/experiment/interop/export_liggghts.rs): 72 facets round, 6 rows up; a facet's
# plane lies R cos(pi/72) from the axis, so a sphere that stays on the radius through a facet's centre meets
# a plane at that distance (Repose's cylinder in the replay has this radius).
CYL_SEGMENTS, CYL_ROWS = 72, 6
CYL_INSET = CYL_R * math.cos(math.pi / CYL_SEGMENTS)
FACET_ANGLE = math.pi / CYL_SEGMENTS


def facet_centre(radial, z):
    """A point (or vector) at `radial` along the radius through the first facet's centre, height z."""
    return [radial * math.cos(FACET_ANGLE), radial * math.sin(FACET_ANGLE), z]


def facet_tangent(about_tangent, about_axis):
    """An angular velocity about the facet's horizontal tangent and about the vertical."""
    return [-about_tangent * math.sin(FACET_ANGLE), about_tangent * math.cos(FACET_ANGLE), about_axis]


def template_spheres():
    """The coal-10-ball template (assets/templates/coal-10-ball.toml) scaled to a 25 mm lump."""
    text = open(os.path.join(REPO, "assets", "templates", "coal-10-ball.toml")).read()
    spheres, centre = [], None
    for line in text.splitlines():
        line = line.split("#")[0].strip()
        if line.startswith("center_m"):
            centre = [float(v) for v in line.split("[")[1].split("]")[0].split(",")]
        elif line.startswith("radius_m"):
            spheres.append(centre + [float(line.split("=")[1])])
    return spheres


def rayleigh_dt(radius, g, nu, rho):
    return math.pi * radius * math.sqrt(rho / g) / (0.1631 * nu + 0.8766)


def materials(g_coal):
    e = lambda g, nu: 2 * g * (1 + nu)
    return f"""hard_particles yes
fix m1 all property/global youngsModulus peratomtype {e(g_coal, NU_COAL):e} {e(STEEL_G, NU_STEEL):e}
fix m2 all property/global poissonsRatio peratomtype {NU_COAL} {NU_STEEL}
fix m3 all property/global coefficientRestitution peratomtypepair 2 {E_CC} {E_CS} {E_CS} {E_CS}
fix m4 all property/global coefficientFriction peratomtypepair 2 {MU_CC} {MU_CS} {MU_CS} {MU_CS}
fix m5 all property/global coefficientRollingFriction peratomtypepair 2 {MUR_CC} {MUR_CS} {MUR_CS} {MUR_CS}
pair_style gran model hertz tangential history rolling_friction cdt
pair_coeff * *
"""


def cylinder_stl(path, radius, height, z0, segments=CYL_SEGMENTS, rows=CYL_ROWS):
    """The open cylinder as the lift deck meshes it: `segments` facets round, `rows` up."""
    with open(path, "w") as f:
        f.write("solid cyl\n")
        for i, k in ((i, k) for k in range(rows) for i in range(segments)):
            a0, a1 = 2 * math.pi * i / segments, 2 * math.pi * (i + 1) / segments
            za, zb = z0 + height * k / rows, z0 + height * (k + 1) / rows
            p = lambda a, z: (radius * math.cos(a), radius * math.sin(a), z)
            for tri in ((p(a0, za), p(a0, zb), p(a1, za)),
                        (p(a1, za), p(a0, zb), p(a1, zb))):
                u = [tri[1][k] - tri[0][k] for k in range(3)]
                v = [tri[2][k] - tri[0][k] for k in range(3)]
                n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
                ln = math.sqrt(sum(c * c for c in n))
                f.write("facet normal %e %e %e\n outer loop\n" % tuple(c / ln for c in n))
                for q in tri:
                    f.write("  vertex %.9e %.9e %.9e\n" % q)
                f.write(" endloop\nendfacet\n")
        f.write("endsolid cyl\n")


# A case: bodies (kind sphere or clump) with position, velocity, angular velocity and, for clumps, an
# orientation quaternion (w, x, y, z) of the template frame; gravity; walls; how long; the sampling.
def cases():
    r = 0.008
    clump_q = [math.cos(0.35), math.sin(0.35) * 0.6, math.sin(0.35) * 0.0, math.sin(0.35) * 0.8]
    return {
        "pair_headon": dict(
            what="two coal spheres (R 8 mm) head-on at 0.5 m/s each, no gravity",
            gravity=False, walls=[], time=0.01,
            bodies=[dict(kind="sphere", radius=r, x=[-0.00801, 0, 0.1], v=[0.5, 0, 0], w=[0, 0, 0]),
                    dict(kind="sphere", radius=r, x=[0.00801, 0, 0.1], v=[-0.5, 0, 0], w=[0, 0, 0])]),
        "pair_oblique_spin": dict(
            what="two coal spheres (R 8 and 6 mm) oblique at 0.8 m/s, both spinning, no gravity",
            gravity=False, walls=[], time=0.012,
            bodies=[dict(kind="sphere", radius=r, x=[-0.0075, -0.003, 0.1], v=[0.5, 0.1, 0], w=[0, 30, 40]),
                    dict(kind="sphere", radius=0.006, x=[0.0075, 0.003, 0.1], v=[-0.3, -0.1, 0.05],
                         w=[-20, 0, 10])]),
        "sphere_plate_roll": dict(
            what="a coal sphere (R 8 mm) on the steel plate, thrown at 0.6 m/s with backspin: slides, rolls, stops",
            gravity=True, walls=["plate"], time=0.5,
            bodies=[dict(kind="sphere", radius=r, x=[0, 0, r], v=[0.6, 0, 0], w=[0, -30, 0])]),
        "sphere_cylinder_moving": dict(
            what="a coal sphere (R 8 mm), spinning and falling, thrown at a facet centre of the lift deck's "
                 "72-facet cylinder mesh while the cylinder rises at 0.03 m/s",
            gravity=True, walls=["cylinder"], time=0.03, cylinder_speed=0.03,
            bodies=[dict(kind="sphere", radius=r, x=facet_centre(CYL_INSET - r - 0.0002, 0.2),
                         v=facet_centre(0.4, -0.1), w=facet_tangent(20.0, 5.0))]),
        "clump_pair_oblique": dict(
            what="two 25 mm coal lumps (coal-10-ball) oblique at 0.6 m/s, both spinning, no gravity",
            gravity=False, walls=[], time=0.02,
            bodies=[dict(kind="clump", x=[-0.014, -0.004, 0.1], v=[0.4, 0.05, 0], w=[0, 10, 20],
                         q=[1, 0, 0, 0]),
                    dict(kind="clump", x=[0.014, 0.004, 0.1], v=[-0.2, -0.05, 0.03], w=[-15, 5, 0],
                         q=clump_q)]),
        "clump_on_clump": dict(
            what="a 25 mm coal lump dropped spinning onto another lying on the steel plate: they roll on each "
                 "other and on the plate until rolling friction stops them",
            gravity=True, walls=["plate"], time=0.8,
            bodies=[dict(kind="clump", x=[0, 0, 0.0105], v=[0, 0, 0], w=[0, 0, 0], q=[1, 0, 0, 0]),
                    dict(kind="clump", x=[0.004, 0.002, 0.034], v=[-0.05, 0.02, -0.1], w=[3, -8, 2],
                         q=clump_q)]),
        "clump_plate_tip": dict(
            what="a 25 mm coal lump dropped tilted and spinning onto the steel plate: it lands, tips and rolls",
            gravity=True, walls=["plate"], time=0.8,
            bodies=[dict(kind="clump", x=[0, 0, 0.02], v=[0.3, 0, -0.2], w=[5, -20, 3], q=clump_q)]),
    }


def deck(name, case, g_coal, folder, spheres):
    r_min = min(s[3] for s in spheres) if any(b["kind"] == "clump" for b in case["bodies"]) else None
    radii = [b["radius"] for b in case["bodies"] if b["kind"] == "sphere"]
    r_small = min([r for r in radii] + ([r_min] if r_min else []))
    dt = 0.2 * rayleigh_dt(r_small, g_coal, NU_COAL, RHO_COAL)
    steps = int(round(case["time"] / dt))
    every = max(1, steps // 200)
    lines = [
        "atom_style granular", "atom_modify map array", "boundary f f f", "newton off",
        "communicate single vel yes", "units si",
        "region box block -0.3 0.3 -0.3 0.3 -0.05 0.5 units box", "create_box 2 box",
        "neighbor 0.002 bin", "neigh_modify delay 0", materials(g_coal), f"timestep {dt:e}",
    ]
    if case["gravity"]:
        lines.append("fix grav all gravity 9.81 vector 0.0 0.0 -1.0")
    if "plate" in case["walls"]:
        lines.append("fix plate all wall/gran model hertz tangential history rolling_friction cdt "
                     "primitive type 2 zplane 0.0")
    if "cylinder" in case["walls"]:
        cylinder_stl(os.path.join(folder, "cyl.stl"), CYL_R, 0.39, 0.0)
        lines += ["fix cyl all mesh/surface file cyl.stl type 2 curvature_tolerant yes",
                  "fix cylwall all wall/gran model hertz tangential history rolling_friction cdt mesh "
                  "n_meshes 1 meshes cyl",
                  f"fix lift all move/mesh mesh cyl linear 0. 0. {case['cylinder_speed']}"]
    clumps = [b for b in case["bodies"] if b["kind"] == "clump"]
    if clumps:
        with open(os.path.join(folder, "clump.multisphere"), "w") as f:
            for s in spheres:
                f.write("%e %e %e %e\n" % tuple(s))
        lines += [
            f"fix pts all particletemplate/multisphere 15485863 atom_type 1 density constant {RHO_COAL} "
            f"nspheres {len(spheres)} ntry 1000000 spheres file clump.multisphere scale 1.0 type 1",
            "fix pdd all particledistribution/discrete/numberbased 32452843 1 pts 1.0",
            "fix integr all multisphere allow_group_and_set yes",
        ]
        for k, b in enumerate(clumps):
            x = b["x"]
            lines += [
                f"region r{k} block {x[0]-1e-7} {x[0]+1e-7} {x[1]-1e-7} {x[1]+1e-7} {x[2]-1e-7} {x[2]+1e-7} units box volume_limit 1e-30",
                f"fix ins{k} all insert/pack seed {[49979687, 49979693][k]} distributiontemplate pdd insert_every once "
                f"overlapcheck no all_in no vel constant {b['v'][0]} {b['v'][1]} {b['v'][2]} "
                f"omega constant {b['w'][0]} {b['w'][1]} {b['w'][2]} "
                f"orientation constant {b['q'][0]} {b['q'][1]} {b['q'][2]} {b['q'][3]} region r{k} particles_in_region 1",
            ]
        # Both bodies are created at step 1 (before its final half kick); the dump starts there.
        lines += ["run 1"] + [f"unfix ins{k}" for k in range(len(clumps))]
    else:
        lines.append("fix integr all nve/sphere")
        for k, b in enumerate(case["bodies"]):
            x, v, w = b["x"], b["v"], b["w"]
            lines += [
                f"create_atoms 1 single {x[0]} {x[1]} {x[2]} units box",
                f"set atom {k + 1} diameter {2 * b['radius']} density {RHO_COAL} vx {v[0]} vy {v[1]} vz {v[2]} "
                f"omegax {w[0]} omegay {w[1]} omegaz {w[2]}",
            ]
    lines += [
        "thermo_modify lost ignore norm no",
        f"dump d all custom {every} traj.dump id x y z vx vy vz omegax omegay omegaz fx fy fz radius",
        "dump_modify d sort id format \"%d %.15e %.15e %.15e %.15e %.15e %.15e %.15e %.15e %.15e %.15e %.15e %.15e %.15e\"",
        f"run {steps}",
    ]
    open(os.path.join(folder, "in.case"), "w").write("\n".join(lines) + "\n")
    return dt, steps, every


def read_dump(path):
    frames, lines = [], open(path).read().split("\n")
    i = 0
    while i < len(lines):
        if lines[i].startswith("ITEM: TIMESTEP"):
            step = int(lines[i + 1])
            n = int(lines[i + 3])
            cols = lines[i + 8].split()[2:]
            atoms = [dict(zip(cols, map(float, lines[i + 9 + k].split()))) for k in range(n)]
            frames.append((step, atoms))
            i += 9 + n
        else:
            i += 1
    return frames


def solve(a, b):
    """Least squares a x = b for a 6-unknown system (normal equations, Gaussian elimination)."""
    n = len(a[0])
    m = [[sum(a[r][i] * a[r][j] for r in range(len(a))) for j in range(n)] +
         [sum(a[r][i] * b[r] for r in range(len(a)))] for i in range(n)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(m[r][c]))
        m[c], m[p] = m[p], m[c]
        for r in range(n):
            if r != c:
                f = m[r][c] / m[c][c]
                m[r] = [m[r][k] - f * m[c][k] for k in range(n + 1)]
    return [m[i][n] / m[i][i] for i in range(n)]


def fitted_orientation(atoms, spheres):
    """The rotation (w, x, y, z) that takes the template's centred sphere centres onto the atoms' (Kabsch).

    LIGGGHTS does not place a clump inserted with `orientation constant q` exactly at q: it rotates the
    Monte Carlo principal axes it found for the template (here about 1.6 degrees away), so the replay
    starts from the orientation the atoms show."""
    import numpy as np
    a = np.array([s[:3] for s in spheres])
    b = np.array([[at[k] for k in "xyz"] for at in atoms])
    a, b = a - a.mean(0), b - b.mean(0)
    u, _, vt = np.linalg.svd(a.T @ b)
    d = np.sign(np.linalg.det(vt.T @ u.T))
    r = vt.T @ np.diag([1, 1, d]) @ u.T
    w = math.sqrt(max(0.0, 1 + r[0, 0] + r[1, 1] + r[2, 2])) / 2
    if w > 1e-6:
        q = [w, (r[2, 1] - r[1, 2]) / (4 * w), (r[0, 2] - r[2, 0]) / (4 * w), (r[1, 0] - r[0, 1]) / (4 * w)]
    else:
        k = int(np.argmax([r[0, 0], r[1, 1], r[2, 2]]))
        v = [0.0, 0.0, 0.0]
        v[k] = math.sqrt(max(0.0, 1 + 2 * r[k, k] - np.trace(r))) / 2
        i, j = (k + 1) % 3, (k + 2) % 3
        v[i] = (r[i, k] + r[k, i]) / (4 * v[k])
        v[j] = (r[j, k] + r[k, j]) / (4 * v[k])
        q = [(r[j, i] - r[i, j]) / (4 * v[k])] + v
    err = float(np.abs(a @ r.T - b).max())
    return [float(c) for c in q], err


def body_state(atoms):
    """Mean of the atoms' centres, its velocity, the body's ω (v_a = u + ω × (x_a − x̄)), the total force."""
    n = len(atoms)
    xm = [sum(a[k] for a in atoms) / n for k in "xyz"]
    vm = [sum(a["v" + k] for a in atoms) / n for k in "xyz"]
    f = [sum(a["f" + k] for a in atoms) for k in "xyz"]
    if n == 1:
        w = [atoms[0]["omega" + k] for k in "xyz"]
    else:
        rows, rhs = [], []
        for a in atoms:
            r = [a[k] - xm[i] for i, k in enumerate("xyz")]
            # ω × r = (wy rz − wz ry, wz rx − wx rz, wx ry − wy rx)
            rows += [[0, r[2], -r[1]], [-r[2], 0, r[0]], [r[1], -r[0], 0]]
            rhs += [a["v" + k] - vm[i] for i, k in enumerate("xyz")]
        w = solve(rows, rhs)
    return xm, vm, w, f


def mesh_edge_probe(keep):
    """A sphere (R 8 mm) thrown radially at 0.4 m/s against the deck's 72-facet cylinder mesh at a facet's
    centre, a quarter of the way to its edge, and at the edge between two facets, at a facet centre of a
    720-facet mesh, and against LIGGGHTS' exact primitive cylinder: peak force, steps in contact, rebound
    speed. Written to results/liggghts-parity/mesh-edges.txt."""
    lines = ["# bench/liggghts-parity/elementary.py: a coal sphere (R 8 mm) thrown radially at 0.4 m/s at the",
             "# inside of the steel cylinder (R 65 mm), no gravity, LIGGGHTS-PUBLIC 3.8",
             "coal,wall,hit,peak_force_n,contact_steps,rebound_over_impact"]
    for coal, g in COALS.items():
        dt = 0.2 * rayleigh_dt(0.008, g, NU_COAL, RHO_COAL)
        for wall, hit_deg in (("primitive", 0.0), ("mesh72", 2.5), ("mesh72", 1.25), ("mesh72", 0.0),
                              ("mesh720", 0.25)):
            folder = os.path.join(keep, f"edge-{coal}-{wall}-{hit_deg}") if keep else tempfile.mkdtemp(prefix="lgt-")
            os.makedirs(folder, exist_ok=True)
            a = math.radians(hit_deg)
            r0 = CYL_R - 0.008 - 0.0003
            deck = ["atom_style granular", "atom_modify map array", "boundary f f f", "newton off",
                    "communicate single vel yes", "units si",
                    "region box block -0.3 0.3 -0.3 0.3 -0.05 0.5 units box", "create_box 2 box",
                    "neighbor 0.002 bin", "neigh_modify delay 0", materials(g), f"timestep {dt:e}"]
            if wall.startswith("mesh"):
                cylinder_stl(os.path.join(folder, "cyl.stl"), CYL_R, 0.39, 0.0, segments=int(wall[4:]))
                deck += ["fix cyl all mesh/surface file cyl.stl type 2 curvature_tolerant yes",
                         "fix w all wall/gran model hertz tangential history rolling_friction cdt mesh n_meshes 1 meshes cyl"]
            else:
                deck += [f"fix w all wall/gran model hertz tangential history rolling_friction cdt primitive type 2 zcylinder {CYL_R} 0.0 0.0"]
            deck += ["fix integr all nve/sphere",
                     f"create_atoms 1 single {r0 * math.cos(a)} {r0 * math.sin(a)} 0.2 units box",
                     f"set atom 1 diameter 0.016 density {RHO_COAL} vx {0.4 * math.cos(a)} vy {0.4 * math.sin(a)} vz 0",
                     "dump d all custom 1 traj.dump id x y z vx vy vz omegax omegay omegaz fx fy fz radius",
                     f"run {int(round(0.01 / dt)) if coal == 'soft' else int(round(0.003 / dt))}"]
            open(os.path.join(folder, "in.case"), "w").write("\n".join(deck) + "\n")
            run = subprocess.run(["liggghts", "-in", "in.case"], cwd=folder, capture_output=True, text=True,
                                 errors="replace")
            if run.returncode != 0:
                sys.exit(f"mesh edge probe: LIGGGHTS failed:\n{run.stdout[-2000:]}")
            frames = read_dump(os.path.join(folder, "traj.dump"))
            forces = [math.hypot(at[0]["fx"], at[0]["fy"]) for _, at in frames]
            end = frames[-1][1][0]
            rebound = -(end["vx"] * math.cos(a) + end["vy"] * math.sin(a)) / 0.4
            facet_deg = 360.0 / int(wall[4:]) if wall.startswith("mesh") else 0.0
            where = ("primitive" if wall == "primitive" else
                     "facet centre" if abs(hit_deg - facet_deg / 2) < 1e-9 else
                     "quarter facet" if abs(hit_deg - facet_deg / 4) < 1e-9 else "edge")
            lines.append(f"{coal},{wall},{where},{max(forces):.4f},{sum(f > 0 for f in forces)},{rebound:.4f}")
    path = os.path.join(REPO, "results", "liggghts-parity", "mesh-edges.txt")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    open(path, "w").write("\n".join(lines) + "\n")
    print("\n".join(lines))


def main():
    keep = sys.argv[sys.argv.index("--keep") + 1] if "--keep" in sys.argv else None
    os.makedirs(OUT, exist_ok=True)
    spheres = template_spheres()
    for name, case in cases().items():
        for coal, g in COALS.items():
            folder = os.path.join(keep, f"{name}-{coal}") if keep else tempfile.mkdtemp(prefix="lgt-")
            os.makedirs(folder, exist_ok=True)
            dt, steps, every = deck(name, case, g, folder, spheres)
            run = subprocess.run(["stdbuf", "-o0", "liggghts", "-in", "in.case", "-log", "log.lammps"],
                                 cwd=folder, capture_output=True, text=True, errors="replace")
            if run.returncode != 0:
                sys.exit(f"{name}-{coal}: LIGGGHTS failed:\n{run.stdout[-2000:]}")
            frames = read_dump(os.path.join(folder, "traj.dump"))
            per_body = 1 if all(b["kind"] == "sphere" for b in case["bodies"]) else len(spheres)
            step0 = frames[0][0]
            rows = ["t_s,body,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,wx_rad_s,wy_rad_s,wz_rad_s,fx_n,fy_n,fz_n"]
            for step, atoms in frames:
                for b in range(len(case["bodies"])):
                    xm, vm, w, f = body_state(atoms[b * per_body:(b + 1) * per_body])
                    rows.append(",".join([f"{(step - step0) * dt:.9e}", str(b)] +
                                         [f"{c:.9e}" for c in xm + vm + w + f]))
            for b, body in enumerate(case["bodies"]):
                if body["kind"] == "clump":
                    body["q_start"], err = fitted_orientation(frames[0][1][b * per_body:(b + 1) * per_body], spheres)
                    assert err < 1e-9, f"{name}: the atoms are not a rigid copy of the template ({err} m)"
            base = os.path.join(OUT, f"{name}-{coal}")
            open(base + ".csv", "w").write("\n".join(rows) + "\n")
            meta = dict(case=name, coal=coal, shear_modulus_coal_pa=g, dt_s=dt, steps=steps, every=every,
                        gravity=case["gravity"], walls=case["walls"],
                        cylinder_speed_m_s=case.get("cylinder_speed", 0.0), cylinder_radius_m=CYL_INSET,
                        what=case["what"], bodies=case["bodies"],
                        coal_coal=dict(restitution=E_CC, static_friction=MU_CC, rolling_friction=MUR_CC),
                        coal_steel=dict(restitution=E_CS, static_friction=MU_CS, rolling_friction=MUR_CS),
                        first_dump_step=step0)
            json.dump(meta, open(base + ".json", "w"), indent=1)
            print(f"{name}-{coal}: {steps} steps of {dt:.3e} s, {len(frames)} samples")
    mesh_edge_probe(keep)


if __name__ == "__main__":
    main()
