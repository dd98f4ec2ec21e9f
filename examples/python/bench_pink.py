"""One differential-IK step with a QP: jointly against Pink, in one Python process.

Not a test: a side-by-side timing. The same Panda (models/panda/panda.urdf,
the fingers removed from Pink's model as they are off jointly's chain), the
same posture and pose target, one step each with joint position and
velocity limits (dt = 10 ms):

* Pink: ``Configuration.update(q)`` (FK and Jacobians) + ``solve_ik`` of one
  ``FrameTask`` with the DAQP solver;
* jointly: ``Solver.step(q, target)`` (FK, Jacobian, the step) of ``qp``
  (Clarabel) and of ``priority`` (null-space projections with saturation).

    pip install pin-pink qpsolvers daqp
    python examples/python/bench_pink.py
"""

import argparse
import statistics
import timeit
from pathlib import Path

import numpy as np

import jointly

URDF = Path(__file__).resolve().parents[2] / "models" / "panda" / "panda.urdf"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--number", type=int, default=2000)
    args = ap.parse_args(argv)
    try:
        import pinocchio as pin
        import pink
        from pink.tasks import FrameTask
    except ImportError as e:
        print(f"Pink is not installed ({e}): pip install pin-pink qpsolvers daqp")
        return None

    dt = 0.01
    model = jointly.load("panda")
    q0 = model.home.copy()
    q_goal = model.project(q0 + 0.1)
    p, quat = model.fk(q_goal)
    target = np.concatenate([p, quat])

    full = pin.buildModelFromUrdf(str(URDF))
    fingers = [full.getJointId(n) for n in full.names if "finger" in n]
    robot = pin.buildReducedModel(full, fingers, pin.neutral(full))
    assert list(robot.names[1:]) == model.joints, (list(robot.names[1:]), model.joints)
    data = robot.createData()
    frame = robot.getFrameId("panda_hand_tcp")
    pin.framesForwardKinematics(robot, data, q_goal)
    assert np.allclose(data.oMf[frame].translation, p, atol=1e-9), "Pinocchio and jointly FK differ"
    goal = pin.SE3(pin.Quaternion(quat[0], *quat[1:]).toRotationMatrix(), p)
    task = FrameTask("panda_hand_tcp", position_cost=1.0, orientation_cost=1.0)
    task.set_target(goal)
    configuration = pink.Configuration(robot, data, q0)

    def pink_step():
        configuration.update(q0)
        return pink.solve_ik(configuration, [task], dt, solver="daqp")

    v = pink_step()
    assert np.all(np.isfinite(v))
    solvers = {k: model.solver(k, dt=dt) for k in ("qp", "priority")}
    q = q0.copy()

    def jointly_step(s):
        q[:] = q0
        return s.step(q, target)

    rows = []
    for _ in range(args.rounds):
        row = {"pink": min(timeit.repeat(pink_step, number=args.number // 4, repeat=3)) / (args.number // 4)}
        for k, s in solvers.items():
            row[k] = min(timeit.repeat(lambda s=s: jointly_step(s), number=args.number, repeat=3)) / args.number
        rows.append(row)
    med = {k: statistics.median(r[k] for r in rows) * 1e6 for k in rows[0]}
    # the first step's direction: both move the TCP towards the goal
    pin.framesForwardKinematics(robot, data, pin.integrate(robot, q0, v * dt))
    d_pink = np.linalg.norm(data.oMf[frame].translation - p)
    version = getattr(pink, "__version__", "?")
    print(f"Pink {version} (DAQP) step: {med['pink']:.1f} µs  (TCP {np.linalg.norm(model.fk(q0)[0] - p) * 1e3:.1f} -> {d_pink * 1e3:.1f} mm)")
    for k in solvers:
        q[:] = q0
        solvers[k].step(q, target)
        d = np.linalg.norm(model.fk(q)[0] - p)
        print(f"jointly {k:8s} step: {med[k]:.1f} µs  -> Pink / jointly = {med['pink'] / med[k]:.1f}x  (TCP -> {d * 1e3:.1f} mm)")
    return med


if __name__ == "__main__":
    main()
