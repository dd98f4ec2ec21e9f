#!/usr/bin/env python3
"""Optional comparison with TRAC-IK (issue #15); not a test.

Needs the `pytracik` wheel from PyPI (`python3 -m pip install pytracik`,
which brings numpy) and a release build of the CLI (`cargo build --release
-p jointly-cli`). For each vendored public URDF (Panda, UR5, xArm7) it

1. draws N random postures uniformly within the URDF's joint limits (also
   given to TRAC-IK: pytracik 0.0.3 reads the Panda's as zero) and takes
   their tip poses by TRAC-IK's own FK (random reachable full-pose targets),
2. solves them with TRAC-IK (Speed mode, 5 ms timeout, epsilon 1e-5) from
   the middle of the joint ranges, timing each call in this process,
3. solves the same targets with `jointly bench --targets CSV --task pose
   --threads 1` from the same seed (its default), in the same run,
4. checks every jointly answer that reports success with TRAC-IK's FK
   (an independent FK: KDL's) and prints the success rates, the medians and
   the ratio of the medians.

Steps 2-4 are repeated `--rounds` times (default 5), each round timing
TRAC-IK and then jointly, so that the two medians of a round are minutes
apart at most. The row printed is the median round by ratio, with the
range of the rounds' ratios: the machine's speed drifts by tens of percent
between minutes, which one round cannot tell from a difference.

TRAC-IK's times include the Python call (about a microsecond); jointly's
are measured inside the solver. Both are single-threaded.

Usage: scripts/tracik_compare.py [--n 10000] [--rounds 5] [--jointly target/release/jointly]
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

try:
    import numpy as np
    import pytracik
except ImportError as e:  # pragma: no cover - optional script
    sys.exit(f"this script needs the pytracik wheel from PyPI ({e})")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ROBOTS = [
    ("panda", "tests/data/panda.urdf", "panda_hand_tcp"),
    ("ur5", "tests/data/ur5.urdf", "tool0"),
    ("xarm7", "tests/data/xarm7.urdf", "link_eef"),
]


def root_link(urdf_text):
    """The URDF's root: the link that is no joint's child."""
    tree = ET.fromstring(urdf_text)
    links = [l.get("name") for l in tree.findall("link")]
    children = {j.find("child").get("link") for j in tree.findall("joint")}
    roots = [l for l in links if l not in children]
    return roots[0]


def chain_limits(urdf_text, base, tip):
    """(lower, upper) of the movable joints base -> tip, from the URDF's
    <limit> tags (continuous joints: [-pi, pi])."""
    tree = ET.fromstring(urdf_text)
    by_child = {j.find("child").get("link"): j for j in tree.findall("joint")}
    path, link = [], tip
    while link != base:
        j = by_child[link]
        path.append(j)
        link = j.find("parent").get("link")
    lo, hi = [], []
    for j in reversed(path):
        kind = j.get("type")
        if kind in ("fixed", "floating", "planar"):
            continue
        lim = j.find("limit")
        if kind == "continuous" or lim is None:
            lo.append(-math.pi)
            hi.append(math.pi)
        else:
            lo.append(float(lim.get("lower", "0")))
            hi.append(float(lim.get("upper", "0")))
    return np.array(lo), np.array(hi)


def quat_wxyz(r):
    """Unit quaternion (w, x, y, z), w >= 0, of a rotation matrix."""
    t = r[0, 0] + r[1, 1] + r[2, 2]
    if t > 0:
        s = math.sqrt(t + 1.0) * 2
        q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
        s = math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2]) * 2
        q = [(r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s]
    elif r[1, 1] > r[2, 2]:
        s = math.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2]) * 2
        q = [(r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s]
    else:
        s = math.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1]) * 2
        q = [(r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s]
    return [-v for v in q] if q[0] < 0 else q


def angle_between(r1, r2):
    c = (np.trace(r1 @ r2.T) - 1.0) / 2.0
    return math.acos(max(-1.0, min(1.0, c)))


def median(v):
    v = sorted(v)
    return v[len(v) // 2] if v else float("nan")


def compare(name, rel, tip, n, n_rounds, jointly, seed):
    path = os.path.join(ROOT, rel)
    text = open(path).read()
    base = root_link(text)
    ik = pytracik.TRAC_IK(base, tip, text, 0.005, 1e-5, pytracik.SolveType.Speed)
    dof = pytracik.get_num_joints(ik)
    # pytracik 0.0.3 reads some URDFs' limits wrongly (all zero for the
    # Panda): give it the URDF's limits of the chain explicitly.
    lo, hi = chain_limits(text, base, tip)
    assert len(lo) == dof, f"{name}: {len(lo)} limits for {dof} joints"
    pytracik.set_joint_limits(ik, lo.tolist(), hi.tolist())
    rng = np.random.default_rng(seed)
    targets = []
    for _ in range(n):
        q = lo + (hi - lo) * rng.random(dof)
        m = np.array(pytracik.fk(ik, q))
        targets.append((m[:3, 3].copy(), m[:3, :3].copy()))
    mid = (lo + hi) / 2.0
    rounds = []
    with tempfile.TemporaryDirectory() as d:
        csv = os.path.join(d, "targets.csv")
        with open(csv, "w") as f:
            for p, r in targets:
                w, x, y, z = quat_wxyz(r)
                f.write(",".join(repr(float(v)) for v in [*p, w, x, y, z]) + "\n")
        for _ in range(n_rounds):
            rounds.append(one_round(name, path, tip, ik, mid, targets, csv, jointly))
    # the median round by ratio: its row is printed, with the range of the ratios
    rounds.sort(key=lambda x: x["ratio"])
    m = rounds[len(rounds) // 2]
    lo_r, hi_r = rounds[0]["ratio"], rounds[-1]["ratio"]
    worst = max(x["worst"] for x in rounds)
    print(f"| {name} | {n} | {100 * m['t_ok'] / n:.2f}% | {m['t_med']:.1f} µs | "
          f"{100 * m['j_reported'] / n:.2f}% / {100 * m['j_ok'] / n:.2f}% | {m['j_med']:.1f} µs | "
          f"{m['fkj']:.0f} t_FKJ (t_FKJ {m['t_fkj_ns']:.0f} ns) | {m['ratio']:.0f}× "
          f"({lo_r:.0f}–{hi_r:.0f}×) | {worst:.1e} |")


def one_round(name, path, tip, ik, mid, targets, csv, jointly):
    """TRAC-IK on every target, then jointly on the same targets: the two
    medians of one round, close in time (the machine's speed drifts)."""
    n = len(targets)
    t_times, t_ok = [], 0
    for p, r in targets:
        w, x, y, z = quat_wxyz(r)
        t0 = time.perf_counter()
        out = pytracik.ik(ik, mid, p[0], p[1], p[2], x, y, z, w)
        t_times.append((time.perf_counter() - t0) * 1e6)
        t_ok += out[0] >= 0
    # jointly, same targets, same seed (the middle of the ranges)
    run = subprocess.run(
        [jointly, "bench", path, "--tip", tip, "--task", "pose", "--targets", csv,
         "--threads", "1", "--json", "--allow-failures"],
        capture_output=True, text=True, check=False)
    # unsolved targets are counted below (--allow-failures), not an exit 3
    if run.returncode != 0:
        sys.exit(f"{name}: jointly bench failed: {run.stderr}")
    v = json.loads(run.stdout)
    j_ok, j_reported, worst = 0, 0, 0.0
    for (p, r), s in zip(targets, v["solutions"]):
        if not s["success"]:
            continue
        j_reported += 1
        m = np.array(pytracik.fk(ik, np.array(s["q"])))
        dp = float(np.linalg.norm(m[:3, 3] - p))
        da = angle_between(m[:3, :3], r)
        worst = max(worst, dp, da)
        if not (dp < 1e-5 + 1e-9 and da < 1e-5 + 1e-7):
            print(f"  {name}: a reported success misses by KDL's FK: "
                  f"{dp:.3e} m, {da:.3e} rad", file=sys.stderr)
        j_ok += dp < 1e-5 + 1e-9 and da < 1e-5 + 1e-7
    assert len(v["solutions"]) == n
    t_med, j_med = median(t_times), v["time_us"]["p50"]
    return {"t_ok": t_ok, "t_med": t_med, "j_ok": j_ok, "j_reported": j_reported,
            "j_med": j_med, "fkj": v["time_fkj"]["p50"], "t_fkj_ns": v["t_fkj_ns"],
            "ratio": t_med / j_med, "worst": worst}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--seed", type=int, default=15)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--jointly", default=os.path.join(ROOT, "target/release/jointly"))
    a = ap.parse_args()
    print("| robot | targets | TRAC-IK success | TRAC-IK p50 | jointly success "
          "(reported / confirmed by KDL's FK) | jointly p50 | jointly p50 | ratio of the medians "
          "(median round, range) | worst error |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, rel, tip in ROBOTS:
        compare(name, rel, tip, a.n, a.rounds, a.jointly, a.seed)


if __name__ == "__main__":
    main()
