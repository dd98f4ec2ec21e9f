#!/usr/bin/env python3
"""Cross-check `jointly fk` against Pinocchio on every model under models/.

For each model file models/*/*.toml (its URDF and tip) and a set of random joint
vectors within the limits, run

    cargo run --release -q -p jointly-cli -- fk <urdf> --tip <tip> --q=<q> --json

(or the binary named by $JOINTLY_BIN) and compare joints, position, rotation,
quaternion (up to sign) and the 6 x n Jacobian (rows vx vy vz wx wy wz at the tip
origin, base axes) with Pinocchio's FK and computeFrameJacobian(LOCAL_WORLD_ALIGNED).
"joints" are the movable joints on the path base -> tip; base = the URDF root.

Mimic joints: Pinocchio loads them as independent joints (its default). When a
mimic joint on the path has its source on the path too, its value is set to
multiplier * source + offset, and jointly gets all movable joints on the path
(jointly's default mode keeps mimic joints in q).

Usage:
    python3 scripts/crosscheck_pinocchio.py [--n 20] [--seed 1] [--tol 1e-9] [--pinocchio-only]

--pinocchio-only does not call jointly: it prints Pinocchio's FK at each model's
home posture and checks Pinocchio's Jacobian against finite differences.
Exit status 0 when everything agrees, 1 otherwise.

Requires: pip install pin numpy (Python >= 3.11 for tomllib).
"""
import argparse
import glob
import json
import os
import subprocess
import sys
import tomllib
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MOVABLE = ("revolute", "continuous", "prismatic")


def read_urdf(path):
    """Joints by name and by child link, and the root link."""
    robot = ET.parse(path).getroot()
    joints, by_child = {}, {}
    for j in robot.findall("joint"):
        lim, mim = j.find("limit"), j.find("mimic")
        d = {
            "name": j.get("name"),
            "type": j.get("type"),
            "parent": j.find("parent").get("link"),
            "child": j.find("child").get("link"),
            "lower": float(lim.get("lower", 0)) if lim is not None else None,
            "upper": float(lim.get("upper", 0)) if lim is not None else None,
            "mimic": None if mim is None else (
                mim.get("joint"), float(mim.get("multiplier", 1)), float(mim.get("offset", 0))),
        }
        joints[d["name"]] = d
        by_child[d["child"]] = d
    links = [l.get("name") for l in robot.findall("link")]
    root = [l for l in links if l not in by_child][0]
    return joints, by_child, root


def path_joints(by_child, base, tip):
    """Movable joint names on the path base -> tip."""
    out, link = [], tip
    while link != base:
        if link not in by_child:
            raise SystemExit(f"{tip} is not below {base}")
        j = by_child[link]
        if j["type"] in MOVABLE:
            out.append(j["name"])
        link = j["parent"]
    return out[::-1]


def models():
    for toml_path in sorted(glob.glob(os.path.join(ROOT, "models", "*", "*.toml"))):
        with open(toml_path, "rb") as fh:
            m = tomllib.load(fh)
        if "urdf" not in m or "tip" not in m:
            continue
        m["urdf_path"] = os.path.join(os.path.dirname(toml_path), m["urdf"])
        m["toml_path"] = toml_path
        yield m


def random_q(rng, joints, names):
    q = {}
    for n in names:
        j = joints[n]
        if j["type"] == "continuous" or j["lower"] is None:
            q[n] = rng.uniform(-np.pi, np.pi)
        else:
            q[n] = rng.uniform(j["lower"], j["upper"])
    apply_mimic(joints, q)
    return q


def apply_mimic(joints, q):
    for n in list(q):
        mim = joints[n]["mimic"]
        if mim is not None and mim[0] in q:
            q[n] = mim[1] * q[mim[0]] + mim[2]


def pin_fk(model, data, urdf_joints, q, base, tip, names):
    """Pose of tip in base and the 6 x len(names) Jacobian (LOCAL_WORLD_ALIGNED, base axes)."""
    qv = pin.neutral(model)
    for n, v in q.items():
        jm = model.joints[model.getJointId(n)]
        if jm.nq == 2:  # continuous joint: (cos, sin)
            qv[jm.idx_q], qv[jm.idx_q + 1] = np.cos(v), np.sin(v)
        else:
            qv[jm.idx_q] = v
    pin.forwardKinematics(model, data, qv)
    pin.updateFramePlacements(model, data)
    tip_id = model.getFrameId(tip)
    o_tip = data.oMf[tip_id]
    o_base = data.oMf[model.getFrameId(base)] if model.existFrame(base) else pin.SE3.Identity()
    rel = o_base.inverse() * o_tip
    J = pin.computeFrameJacobian(model, data, qv, tip_id, pin.LOCAL_WORLD_ALIGNED)
    Rb = o_base.rotation.T
    J = np.vstack([Rb @ J[:3], Rb @ J[3:]])
    cols = [model.joints[model.getJointId(n)].idx_v for n in names]
    return rel.translation.copy(), rel.rotation.copy(), J[:, cols]


def quat_wxyz(R):
    qq = pin.Quaternion(R)
    return np.array([qq.w, qq.x, qq.y, qq.z])


def run_jointly(urdf, tip, base, root, qlist):
    qs = ",".join(repr(float(v)) for v in qlist)
    args = ["fk", urdf, "--tip", tip, f"--q={qs}", "--json"]
    if base != root:
        args[3:3] = ["--base", base]
    binary = os.environ.get("JOINTLY_BIN")
    cmd = [binary] + args if binary else ["cargo", "run", "--release", "-q", "-p", "jointly-cli", "--"] + args
    res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if res.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}\n{res.stderr.strip()}")
    return json.loads(res.stdout)


def fd_check(model, data, urdf_joints, q, base, tip, names, h=1e-6):
    """Max difference between Pinocchio's Jacobian and central finite differences."""
    _, _, J = pin_fk(model, data, urdf_joints, q, base, tip, names)
    err = 0.0
    for k, n in enumerate(names):
        qp, qm = dict(q), dict(q)
        qp[n] += h
        qm[n] -= h
        pp, Rp, _ = pin_fk(model, data, urdf_joints, qp, base, tip, names)
        pm, Rm, _ = pin_fk(model, data, urdf_joints, qm, base, tip, names)
        v = (pp - pm) / (2 * h)
        W = (Rp - Rm) / (2 * h) @ ((Rp + Rm) / 2).T
        w = np.array([W[2, 1], W[0, 2], W[1, 0]])
        err = max(err, np.abs(np.concatenate([v, w]) - J[:, k]).max())
    return err


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=20, help="random joint vectors per model")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument("--pinocchio-only", action="store_true")
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)
    ok = True
    for m in models():
        urdf, tip = m["urdf_path"], m["tip"]
        joints, by_child, root = read_urdf(urdf)
        base = m.get("base", root)
        names = path_joints(by_child, base, tip)
        model = pin.buildModelFromUrdf(urdf)
        data = model.createData()
        label = os.path.relpath(m["toml_path"], ROOT)
        if a.pinocchio_only:
            home = {n: float(m.get("home", {}).get(n, 0.0)) for n in names}
            apply_mimic(joints, home)
            p, R, J = pin_fk(model, data, joints, home, base, tip, names)
            fd = max(fd_check(model, data, joints, random_q(rng, joints, names), base, tip, names)
                     for _ in range(3))
            good = fd < 1e-6
            ok &= good
            print(f"{label}: {len(names)} joints on {base} -> {tip}; home position "
                  f"{np.array2string(p, precision=6)}; |J - finite diff| = {fd:.1e} "
                  f"{'ok' if good else 'FAIL'}")
            continue
        worst = {"position": 0.0, "rotation": 0.0, "quaternion": 0.0, "jacobian": 0.0}
        try:
            for _ in range(a.n):
                q = random_q(rng, joints, names)
                p, R, J = pin_fk(model, data, joints, q, base, tip, names)
                out = run_jointly(urdf, tip, base, root, [q[n] for n in names])
                if list(out["joints"]) != names:
                    raise RuntimeError(f"joints differ: jointly {out['joints']} vs {names}")
                worst["position"] = max(worst["position"], np.abs(np.array(out["position"]) - p).max())
                worst["rotation"] = max(worst["rotation"], np.abs(np.array(out["rotation"]) - R).max())
                qw = quat_wxyz(R)
                qj = np.array(out["quaternion"])
                worst["quaternion"] = max(worst["quaternion"], min(np.abs(qj - qw).max(), np.abs(qj + qw).max()))
                Jj = np.array(out["jacobian"], dtype=float).reshape(6, len(names))
                worst["jacobian"] = max(worst["jacobian"], np.abs(Jj - J).max())
        except (RuntimeError, KeyError, ValueError) as e:
            print(f"{label}: ERROR {e}")
            ok = False
            continue
        good = all(v <= a.tol for v in worst.values())
        ok &= good
        print(f"{label}: {len(names)} joints, {a.n} samples, max errors "
              + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()) + ("  ok" if good else "  FAIL"))
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
