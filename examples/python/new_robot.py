"""A new coupled robot from Python: a URDF and a model file written here.

The robot is a planar arm whose third joint is driven by a parallelogram
(it mirrors the second, as Harmony's virtual joint) and whose wrist follows
the shoulder through a polynomial. Nothing but the two files describes it:

    python examples/python/new_robot.py --out /tmp/my_robot
"""

import argparse
import tempfile
from pathlib import Path

import numpy as np

import jointly

URDF = """<?xml version="1.0"?>
<robot name="parallelogram_arm">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="l4"/><link name="tool"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="2"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="l1"/><child link="l2"/><origin xyz="0.4 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="2"/>
  </joint>
  <joint name="parallelogram" type="revolute">
    <parent link="l2"/><child link="l3"/><origin xyz="0.3 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="2"/>
  </joint>
  <joint name="wrist" type="revolute">
    <parent link="l3"/><child link="l4"/><origin xyz="0.2 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="2"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="l4"/><child link="tool"/><origin xyz="0.1 0 0"/>
  </joint>
</robot>
"""

MODEL = """name = "parallelogram-arm"
urdf = "arm.urdf"
tip = "tool"
task = "position"

[home]
shoulder = 0.3
elbow = 0.8

[[constraint]]
kind = "mirror"
joint = "parallelogram"
of = "elbow"

[[constraint]]
kind = "polynomial"
joint = "wrist"
units = "deg"
coefficients = [0.0, 0.5, 0.002]
input = { kind = "joint", joint = "shoulder" }
"""


def write_robot(directory):
    """Writes arm.urdf and arm.toml into `directory`; returns the model file."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "arm.urdf").write_text(URDF)
    (directory / "arm.toml").write_text(MODEL)
    return directory / "arm.toml"


def run(directory):
    """Loads the robot, solves with priority and CPG, and a batch; returns a summary."""
    model = jointly.load(write_robot(directory))
    print(model)
    for c in model.constraints:
        print("  coupling:", c["equation"])
    p, _ = model.fk(model.home)
    target = p + np.array([-0.1, 0.15, 0.0])
    out = {"model": model, "target": target}
    for kind in ("priority", "cpg"):
        r = model.solver(kind).solve(target)
        worst = max(abs(v) for v in r.constraint_errors.values())
        print(f"  {kind:8s} {r.status:10s} {r.iterations:3d} iterations, "
              f"task error {r.task_error:.2e} m, max |c| {np.degrees(worst):.2e} deg")
        out[kind] = r
    targets = model.random_targets(1000, seed=1)
    Q, status, info = model.solve_batch(targets, kind="priority")
    print(f"  batch of 1000 random reachable targets: {np.mean(status == 'converged'):.1%} converged, "
          f"max |c| {info['constraint_error'].max():.1e} rad")
    out["batch"] = (Q, status, info)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="directory for arm.urdf and arm.toml (default: a temporary one)")
    args = ap.parse_args(argv)
    if args.out:
        return run(args.out)
    with tempfile.TemporaryDirectory() as d:
        return run(d)


if __name__ == "__main__":
    main()
