"""Scale a batch out on Ray: shard a large target set over Ray tasks.

On one machine ``Model.solve_batch`` already uses every core (rayon, the GIL
released): use it directly. Ray is for more machines than one. Each Ray task
loads the model itself (a model is a few kB of text to ship), solves its
chunk with ``solve_batch`` on ``--threads-per-task`` threads and writes one
``.npy`` per array and chunk (``chunk-00000-q.npy``, ``-status.npy``,
``-converged.npy``, ``-iterations.npy``, ``-time_us.npy``) plus a
``manifest.json``. The targets go to the object store once, so every task
reads its slice without a copy. Each chunk passes ``first_index`` (its
offset in the set), so the answers are those of one ``solve_batch`` over the
whole set, whatever the chunking (for the QP, which keeps state within a
solver, with a ``--chunk`` that is a multiple of 64, as the default).

    python examples/python/ray_batch.py --model panda --n 1000000 --out /tmp/ik
    python examples/python/ray_batch.py --address auto ...   # an existing cluster

On a cluster every node needs the ``jointly`` wheel (for instance
``ray.init(runtime_env={"pip": ["/path/to/jointly-*.whl"]})``) and ``--out``
on a shared file system.
"""

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

import jointly

try:
    import ray
except ImportError:  # the module stays importable for --help and for tests that skip
    ray = None


def solve_chunk(spec, targets, start, stop, kind, threads, out_dir, index, settings):
    """One Ray task: targets[start:stop] solved by solve_batch, written as .npy files."""
    model = jointly.load(spec)
    t0 = time.perf_counter()
    Q, status, info = model.solve_batch(targets[start:stop], kind=kind, threads=threads,
                                        first_index=start, **settings)
    wall = time.perf_counter() - t0
    stem = Path(out_dir) / f"chunk-{index:05d}"
    files = {}
    for name, array in (("q", Q), ("status", status), ("converged", info["converged"]),
                        ("iterations", info["iterations"]), ("time_us", info["time_us"])):
        path = f"{stem}-{name}.npy"
        np.save(path, array)
        files[name] = path
    return {"index": index, "start": start, "stop": stop, "files": files,
            "converged": int(info["converged"].sum()), "wall_s": wall}


def run(spec, targets, out_dir, chunk=65_536, kind="global", threads_per_task=1,
        address=None, num_cpus=None, settings=None):
    """Solves every target of `targets` on Ray; returns the manifest (also written to out_dir)."""
    if ray is None:
        raise RuntimeError("ray is not installed (pip install ray)")
    if chunk < 1 or threads_per_task < 1:
        raise ValueError("chunk and threads_per_task must be at least 1")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if not ray.is_initialized():
        ray.init(address=address, num_cpus=num_cpus, include_dashboard=False,
                 log_to_driver=False, configure_logging=False)
    module = sys.modules[solve_chunk.__module__]
    if module.__name__ != "__main__":
        # ship solve_chunk by value, so workers need jointly and numpy, not this file
        ray.cloudpickle.register_pickle_by_value(module)
    task = ray.remote(num_cpus=threads_per_task)(solve_chunk)
    ref = ray.put(np.ascontiguousarray(targets, dtype=np.float64))
    t0 = time.perf_counter()
    pending = [
        task.remote(spec, ref, start, min(start + chunk, len(targets)), kind, threads_per_task,
                    str(out_dir), i, settings or {})
        for i, start in enumerate(range(0, len(targets), chunk))
    ]
    chunks = sorted(ray.get(pending), key=lambda c: c["index"])
    manifest = {"model": spec, "kind": kind, "n": len(targets), "chunk": chunk,
                "settings": settings or {}, "wall_s": time.perf_counter() - t0,
                "converged": sum(c["converged"] for c in chunks), "chunks": chunks}
    (out_dir / "manifest.json").write_text(json.dumps(manifest, indent=1))
    return manifest


def load_results(manifest, name="q"):
    """One array of the run, the chunks concatenated in target order."""
    return np.concatenate([np.load(c["files"][name]) for c in manifest["chunks"]])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="panda")
    ap.add_argument("--n", type=int, default=1_000_000, help="random reachable targets")
    ap.add_argument("--targets", help="an (N, 3|7) .npy file instead of random targets")
    ap.add_argument("--chunk", type=int, default=65_536, help="targets per Ray task")
    ap.add_argument("--kind", default="global")
    ap.add_argument("--threads-per-task", type=int, default=1)
    ap.add_argument("--address", help="Ray cluster address (default: a local Ray)")
    ap.add_argument("--num-cpus", type=int, help="CPUs of the local Ray")
    ap.add_argument("--out", default="ray_batch_out")
    args = ap.parse_args(argv)
    model = jointly.load(args.model)
    targets = np.load(args.targets, mmap_mode="r") if args.targets else model.random_targets(args.n)
    manifest = run(args.model, targets, args.out, args.chunk, args.kind, args.threads_per_task,
                   args.address, args.num_cpus)
    n = manifest["n"]
    print(f"{n} targets in {len(manifest['chunks'])} chunks: {manifest['converged'] / max(n, 1):.2%} "
          f"converged, {manifest['wall_s']:.1f} s ({n / manifest['wall_s']:.0f} targets/s); "
          f"results in {args.out}/")
    return manifest


if __name__ == "__main__":
    main()
