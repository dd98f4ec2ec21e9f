"""The binding's cost: the same solves timed from Python and inside Rust, in one process.

* per call: ``timeit`` of ``Solver.solve(target, seed)`` and of
  ``Solver.solve_into(q, target)`` (q reset from the seed first) against
  ``Solver.time_solve``, the same solve looped inside Rust;
* batch: ``Model.solve_batch`` of N random reachable Panda poses: its wall
  time from Python against ``info["wall_s"]``, the Rust ``solve_batch``'s own
  wall time inside the same call (and against ``jointly bench panda --n N``).

    python examples/python/bench_overhead.py --rounds 7
"""

import argparse
import statistics
import time
import timeit

import numpy as np

import jointly


def per_call(model_name, kind, rounds, number):
    model = jointly.load(model_name)
    solver = model.solver(kind)
    seed = model.home.copy()
    # a target a small motion away: FK of a nearby posture on the couplings
    p, quat = model.fk(model.project(seed + 0.05))
    target = np.concatenate([p, quat]) if model.tasks[0]["kind"] == "pose" else p
    q = seed.copy()
    assert solver.solve(target, seed).status == "converged"

    def reset_and_solve_into():
        q[:] = seed
        solver.solve_into(q, target)

    reset_cost = min(timeit.repeat(lambda: q.__setitem__(slice(None), seed), number=number, repeat=5)) / number
    rows = []
    for _ in range(rounds):
        rust = solver.time_solve(target, seed, repeat=number)
        py_solve = min(timeit.repeat(lambda: solver.solve(target, seed), number=number, repeat=3)) / number * 1e6
        py_into = min(timeit.repeat(reset_and_solve_into, number=number, repeat=3)) / number * 1e6 - reset_cost * 1e6
        rows.append((rust, py_solve, py_into))
    rust = statistics.median(r[0] for r in rows)
    solve = statistics.median(r[1] for r in rows)
    into = statistics.median(r[2] for r in rows)
    iterations = solver.last.iterations
    print(f"{model_name:8s} {kind:9s} {iterations:2d} it: Rust {rust:6.2f} µs | solve {solve:6.2f} µs "
          f"(+{solve - rust:.2f}) | solve_into {into:6.2f} µs (+{into - rust:.2f})")
    return rust, solve, into


def batch(n, rounds):
    model = jointly.load("panda")
    targets = model.random_targets(n, seed=0)  # as `jointly bench panda --n N` (rng seed 0)
    rates, ratios = [], []
    for _ in range(rounds):
        t0 = time.perf_counter()
        Q, status, info = model.solve_batch(targets, seed="mid_range")
        wall = time.perf_counter() - t0
        rates.append(n / wall)
        ratios.append(info["wall_s"] / wall)  # Rust solve_batch's own wall over the whole call
    print(f"solve_batch panda, {n} poses, every core: {statistics.median(rates):.0f} targets/s from Python, "
          f"{statistics.median(ratios):.4f}x the throughput of the Rust solve_batch inside the same call "
          f"(median of {rounds}; {np.mean(status == 'converged'):.2%} converged)")
    return statistics.median(rates), statistics.median(ratios)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--number", type=int, default=2000)
    ap.add_argument("--batch", type=int, default=10_000)
    args = ap.parse_args(argv)
    for model_name, kind in (("harmony", "jik"), ("harmony", "priority"), ("panda", "priority"), ("harmony", "qp")):
        per_call(model_name, kind, args.rounds, args.number if kind != "qp" else args.number // 10)
    batch(args.batch, args.rounds)


if __name__ == "__main__":
    main()
