"""The binding's cost: the same solves timed from Python and inside Rust, in one process.

* per call: ``timeit`` of ``Solver.solve(target, seed)`` and of
  ``Solver.solve_into(q, target)`` (q reset from the seed first) against
  ``Solver.time_solve``, the same solve looped inside Rust, in interleaved
  samples (minimum over the samples, and the median of paired differences);
* batch: ``Model.solve_batch`` of N random reachable Panda poses (global IK,
  every core, an iteration budget so the work does not depend on the load):
  its throughput from Python against ``info["wall_s"]``, the Rust
  ``solve_batch``'s own wall time inside the same call, and, with
  ``--rust``, against a plain Rust process doing the same batch
  (``crates/jointly-py/examples/batch_throughput.rs``), run between the
  Python rounds.

    cargo build --release -p jointly-py --example batch_throughput
    python examples/python/bench_overhead.py --rounds 7 --rust target/release/examples/batch_throughput
"""

import argparse
import statistics
import subprocess
import time
import timeit

import numpy as np

import jointly


def per_call(model_name, kind, samples, number):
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
    # Interleaved samples of `number` calls each (a few ms): Rust, solve,
    # solve_into, again and again, so a change of the machine's load hits all
    # three alike. The per-call times are the minimum over the samples
    # (timeit's advice: the least disturbed), the overheads also the median
    # of the paired differences.
    rows = []
    for _ in range(samples):
        rust = solver.time_solve(target, seed, repeat=number)
        py_solve = timeit.timeit(lambda: solver.solve(target, seed), number=number) / number * 1e6
        py_into = (timeit.timeit(reset_and_solve_into, number=number) / number - reset_cost) * 1e6
        rows.append((rust, py_solve, py_into))
    rust, solve, into = (min(r[k] for r in rows) for k in range(3))
    d_solve = statistics.median(r[1] - r[0] for r in rows)
    d_into = statistics.median(r[2] - r[0] for r in rows)
    iterations = solver.last.iterations
    print(f"{model_name:8s} {kind:9s} {iterations:2d} it: Rust {rust:6.2f} µs | solve {solve:6.2f} µs "
          f"(+{solve - rust:.2f}; paired median +{d_solve:.2f}) | solve_into {into:6.2f} µs "
          f"(+{into - rust:.2f}; paired median +{d_into:.2f})")
    return rust, solve, into


def rust_batch(binary, n, budget):
    """One round of the plain Rust batch: its targets/s and converged count."""
    out = subprocess.run([binary, "--n", str(n), "--budget-iterations", str(budget)],
                         check=True, capture_output=True, text=True).stdout.split()
    return float(out[out.index("targets/s") + 1]), int(out[out.index("converged") + 1])


def batch(n, rounds, budget, rust=None):
    model = jointly.load("panda")
    targets = model.random_targets(n, seed=0)  # as random_reachable_targets(model, n, 0) in Rust
    settings = {"budget_iterations": budget} if budget > 0 else {}
    rates, ratios, rust_rates = [], [], []
    for _ in range(rounds):
        t0 = time.perf_counter()
        Q, status, info = model.solve_batch(targets, seed="mid_range", **settings)
        wall = time.perf_counter() - t0
        rates.append(n / wall)
        ratios.append(info["wall_s"] / wall)  # Rust solve_batch's own wall over the whole call
        if rust:
            rate, converged = rust_batch(rust, n, budget)
            rust_rates.append(rate)
            if budget > 0:
                assert converged == int(info["converged"].sum()), (converged, info["converged"].sum())
    rate = statistics.median(rates)
    budget_text = f"budget {budget} iterations" if budget > 0 else "5 ms budget"
    print(f"solve_batch panda, {n} poses, every core, {budget_text}: {rate:.0f} targets/s from Python, "
          f"{statistics.median(ratios):.4f}x the throughput of the Rust solve_batch inside the same call "
          f"(median of {rounds}; {np.mean(status == 'converged'):.2%} converged)")
    if rust:
        r = statistics.median(rust_rates)
        print(f"plain Rust process, same batch: {r:.0f} targets/s (median of {rounds}, rounds alternated): "
              f"Python / Rust = {rate / r:.3f}")
    return rate, statistics.median(ratios)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5, help="batch rounds")
    ap.add_argument("--samples", type=int, default=30, help="interleaved per-call samples")
    ap.add_argument("--number", type=int, default=2000)
    ap.add_argument("--batch", type=int, default=10_000)
    ap.add_argument("--budget-iterations", type=int, default=2000,
                    help="global IK budget per target (0: the default 5 ms time budget)")
    ap.add_argument("--rust", help="the batch_throughput example binary, run between the Python rounds")
    args = ap.parse_args(argv)
    for model_name, kind in (("harmony", "jik"), ("harmony", "priority"), ("panda", "priority"), ("harmony", "qp")):
        per_call(model_name, kind, args.samples, args.number if kind != "qp" else args.number // 10)
    batch(args.batch, args.rounds, args.budget_iterations, args.rust)


if __name__ == "__main__":
    main()
