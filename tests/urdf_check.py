#!/usr/bin/env python3
"""Checks the robot descriptions in urdf/ independently of the Rust loader.

Every link has inertial, visual and collision; masses are positive; each
inertia tensor is positive definite, satisfies the triangle inequality and
matches the link's collision solids at a uniform density; joint limits are
valid; every visual's material has a colour; the loop sidecar's joints name
existing links and close at the reference configuration.

Needs: pip install yourdfpy==0.0.60   (parses URDF, forward kinematics)
Run:   python3 tests/urdf_check.py     (exit status 1 if any check fails)
"""

import math
import sys
import tomllib
from pathlib import Path

import numpy as np
import yourdfpy

URDF_DIR = Path(__file__).resolve().parent.parent / "urdf"

SHIELD_LINKS = {
    "base", "canopy", "caving_shield", "front_link", "rear_link",
    "leg_left_barrel", "leg_left_piston", "leg_right_barrel", "leg_right_piston",
    "ram_barrel", "ram_rod", "push_bar", "balance_jack_barrel", "balance_jack_rod",
}
SHIELD_PRISMATIC = {"leg_left", "leg_right", "ram", "balance_jack"}
SHIELD_MASS_KG = 12_000.0
LINE_PAN_LINKS = {"line_pan", "push_lug"}
LINE_PAN_MASS_KG = 1_500.0
RAM_A1_M2, RAM_A2_M2 = 0.0154, 0.0083

passed, failed = 0, 0


def check(ok, what):
    global passed, failed
    if ok:
        passed += 1
    else:
        failed += 1
        print(f"FAILED {what}")


def solid(geometry):
    """(volume m^3, inertia about own centre per kg) of a box or cylinder (axis z)."""
    if geometry.box is not None:
        x, y, z = geometry.box.size
        return x * y * z, np.diag([y*y + z*z, x*x + z*z, x*x + y*y]) / 12.0
    if geometry.cylinder is not None:
        r, h = geometry.cylinder.radius, geometry.cylinder.length
        a = (3*r*r + h*h) / 12.0
        return math.pi * r * r * h, np.diag([a, a, r*r / 2.0])
    return None


def inertia_from_collisions(link):
    """Mass-weighted inertia about the inertial origin, link mass spread uniformly over the solids."""
    parts = [(solid(c.geometry), c.origin) for c in link.collisions]
    if any(p[0] is None for p in parts):
        return None
    total_volume = sum(v for (v, _), _ in parts)
    com = link.inertial.origin[:3, 3]
    rot = link.inertial.origin[:3, :3]
    inertia = np.zeros((3, 3))
    for (v, per_kg), origin in parts:
        m = link.inertial.mass * v / total_volume
        r = origin[:3, :3]
        d = origin[:3, 3] - com
        inertia += m * (r @ per_kg @ r.T) + m * (d @ d * np.eye(3) - np.outer(d, d))
    centre = sum(v * o[:3, 3] for (v, _), o in parts) / total_volume
    return rot.T @ inertia @ rot, centre


def check_links(name, urdf, expected_links):
    robot = urdf.robot
    links = {l.name for l in robot.links}
    check(links == expected_links, f"{name}: links {sorted(links)} != {sorted(expected_links)}")
    colours = {m.name for m in robot.materials if m.color is not None}
    for link in robot.links:
        where = f"{name}: link '{link.name}'"
        check(link.inertial is not None, f"{where}: has <inertial>")
        check(len(link.visuals) > 0, f"{where}: has <visual>")
        check(len(link.collisions) > 0, f"{where}: has <collision>")
        for v in link.visuals:
            has_colour = v.material is not None and (v.material.color is not None or v.material.name in colours)
            check(has_colour, f"{where}: visual material has a colour")
        if link.inertial is None:
            continue
        mass = link.inertial.mass
        check(mass is not None and mass > 0.0, f"{where}: mass {mass} > 0")
        inertia = np.asarray(link.inertial.inertia, dtype=float)
        check(np.allclose(inertia, inertia.T), f"{where}: inertia symmetric")
        eig = np.linalg.eigvalsh(inertia)
        check(bool(np.all(eig > 0.0)), f"{where}: inertia positive definite, eigenvalues {eig}")
        a, b, c = sorted(eig)
        check(a + b >= c * (1 - 1e-9), f"{where}: principal moments {a:.4g} + {b:.4g} >= {c:.4g}")
        solids = inertia_from_collisions(link)
        check(solids is not None, f"{where}: collisions are boxes/cylinders")
        if solids is not None:
            from_geometry, centre = solids
            scale = np.abs(inertia).max()
            check(np.abs(from_geometry - inertia).max() <= 1e-3 * scale,
                  f"{where}: inertia {inertia.tolist()} matches its solids {from_geometry.round(4).tolist()}")
            check(np.linalg.norm(centre - link.inertial.origin[:3, 3]) < 1e-4,
                  f"{where}: inertial origin {link.inertial.origin[:3, 3]} is the solids' centroid {centre}")


def check_joints(name, urdf):
    for j in urdf.robot.joints:
        where = f"{name}: joint '{j.name}'"
        check(j.parent in urdf.link_map and j.child in urdf.link_map, f"{where}: links exist")
        if j.type in ("revolute", "prismatic"):
            lim = j.limit
            ok = (lim is not None and lim.lower is not None and lim.upper is not None
                  and lim.lower < lim.upper and lim.lower <= 0.0 <= lim.upper
                  and lim.effort is not None and lim.effort >= 0.0
                  and lim.velocity is not None and lim.velocity > 0.0)
            check(ok, f"{where}: limit {lim} valid and contains 0")
        if j.type in ("revolute", "prismatic", "continuous"):
            check(abs(np.linalg.norm(j.axis) - 1.0) < 1e-9, f"{where}: unit axis {j.axis}")


def pose(origin):
    xyz = np.asarray(origin.get("xyz", [0, 0, 0]), dtype=float)
    r, p, y = origin.get("rpy", [0, 0, 0])
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    t = np.eye(4)
    t[:3, :3] = rz @ ry @ rx
    t[:3, 3] = xyz
    return t


def check_loops(name, urdf, sidecar):
    loops = tomllib.loads(sidecar.read_text())["joint"]
    names = [j.name for j in urdf.robot.joints] + [l["name"] for l in loops]
    check(len(names) == len(set(names)), f"{sidecar.name}: joint names unique")
    root = urdf.base_link
    for l in loops:
        where = f"{sidecar.name}: loop joint '{l['name']}'"
        check(l["type"] in ("revolute", "fixed", "spherical"), f"{where}: type {l['type']}")
        ok = l["parent"] in urdf.link_map and l["child"] in urdf.link_map
        check(ok, f"{where}: parent '{l['parent']}' and child '{l['child']}' exist")
        check(abs(np.linalg.norm(l["axis"]) - 1.0) < 1e-6, f"{where}: unit axis {l['axis']}")
        if not ok:
            continue
        via_parent = urdf.get_transform(l["parent"], root) @ pose(l["parent_origin"])
        via_child = urdf.get_transform(l["child"], root) @ pose(l["child_origin"])
        gap = np.abs(via_parent - via_child).max()
        check(gap < 1e-5, f"{where}: frames coincide at the reference configuration (gap {gap:.2e})")
    return loops


def main():
    shield = yourdfpy.URDF.load(str(URDF_DIR / "shield_support.urdf"), load_meshes=False)
    check(shield.validate(), "shield_support.urdf: yourdfpy validate()")
    check_links("shield_support.urdf", shield, SHIELD_LINKS)
    check_joints("shield_support.urdf", shield)
    prismatic = {j.name for j in shield.robot.joints if j.type == "prismatic"}
    check(prismatic == SHIELD_PRISMATIC, f"shield_support.urdf: prismatic joints {sorted(prismatic)}")
    ram = shield.joint_map["ram"]
    check(ram.limit.upper - ram.limit.lower >= 0.7, f"ram stroke {ram.limit.upper - ram.limit.lower} m >= 0.7 m")
    check(abs(shield.link_map["ram_barrel"].collisions[0].geometry.cylinder.radius * 2 - 0.17) < 1e-9, "ram barrel OD")
    bore_m = math.sqrt(4 * RAM_A1_M2 / math.pi)
    rod_m = shield.link_map["ram_rod"].collisions[0].geometry.cylinder.radius * 2
    a2 = math.pi / 4 * (bore_m**2 - rod_m**2)
    check(abs(a2 - RAM_A2_M2) < 1e-4, f"ram rod diameter {rod_m} m gives A2 = {a2:.5f} m^2")
    total = sum(l.inertial.mass for l in shield.robot.links)
    check(abs(total - SHIELD_MASS_KG) < 1.0, f"shield total mass {total} kg")
    heaviest = max(shield.robot.links, key=lambda l: l.inertial.mass).name
    check(heaviest == "base", f"heaviest link is {heaviest}")
    loops = check_loops("shield_support.urdf", shield, URDF_DIR / "shield_support.loops.toml")
    check(len(loops) == 4, f"{len(loops)} loop joints")

    pan = yourdfpy.URDF.load(str(URDF_DIR / "line_pan.urdf"), load_meshes=False)
    check(pan.validate(), "line_pan.urdf: yourdfpy validate()")
    check_links("line_pan.urdf", pan, LINE_PAN_LINKS)
    check_joints("line_pan.urdf", pan)
    total = sum(l.inertial.mass for l in pan.robot.links)
    check(abs(total - LINE_PAN_MASS_KG) < 1.0, f"line pan total mass {total} kg")

    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
