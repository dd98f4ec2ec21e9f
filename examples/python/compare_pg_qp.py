"""Harmony's circle tracked by PG, CPG, priority and the QP formulations.

Prints the paper's metrics (Table I) per solver and, when matplotlib is
installed, plots every coupling's error against time on a log scale (the
paper's Fig. 4) into one PNG:

    python examples/python/compare_pg_qp.py --plane frontal --out compare.png
"""

import argparse

import numpy as np

import jointly


def compare(plane="frontal", trajectory="circle", speed="constant"):
    """Tracks the trajectory with every solver but J-IK; returns jointly.track's dict."""
    model = jointly.load("harmony")
    solvers = [k for k in jointly.solvers() if k != "jik"]  # pg, cpg, priority, the QPs
    res = jointly.track(model, trajectory, solvers=solvers, plane=plane, speed=speed)
    res["shape"] = trajectory
    return res


def table(res):
    """The metrics as Markdown lines."""
    names = res["constraints"]
    head = "| solver | I# median (IQR) | E3D mm | " + " | ".join(f"|c| {n} deg" for n in names) + " | S_M | failed |"
    lines = [head, "|" + "---|" * (5 + len(names))]
    for name, run in res["runs"].items():
        m = run["metrics"]
        errs = " | ".join(f"{m['constraint_errors_deg'][n]:.3g}" for n in names)
        lines.append(
            f"| {run['label']} | {m['iterations_median']:g} ({m['iterations_iqr']:g}) | "
            f"{m['e3d_mm']:.3g} | {errs} | {m['smoothness']:.4g} | {m['failed_points']} |"
        )
    return lines


def plot(res, out):
    """One panel per coupling, |error| in degrees against time; False without matplotlib."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    names = res["constraints"]
    fig, axes = plt.subplots(len(names), 1, figsize=(8, 3 * len(names)), sharex=True, squeeze=False)
    for ax, name in zip(axes[:, 0], names):
        for run in res["runs"].values():
            err = np.abs(run["constraint_errors"][name])
            ax.semilogy(res["t"], np.maximum(err, 1e-18), label=run["label"])
        ax.set_title(name, fontsize="medium")
        ax.set_ylabel("|c| (deg)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0, 0].legend(loc="upper right", fontsize="small")
    axes[-1, 0].set_xlabel("t (s)")
    fig.suptitle(f"Harmony, coupling errors along the {res.get('shape', 'path')} (exact zeros drawn at 1e-18)")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return True


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plane", default="frontal", choices=["frontal", "sagittal", "horizontal"])
    ap.add_argument("--trajectory", default="circle", choices=["circle", "square"])
    ap.add_argument("--speed", default="constant", choices=["constant", "variable"])
    ap.add_argument("--out", default="compare_pg_qp.png", help="the plot (PNG)")
    ap.add_argument("--no-plot", action="store_true")
    args = ap.parse_args(argv)
    res = compare(args.plane, args.trajectory, args.speed)
    print("\n".join(table(res)))
    if not args.no_plot:
        if plot(res, args.out):
            print(f"plot: {args.out}")
        else:
            print("matplotlib is not installed (pip install matplotlib): no plot")
    return res


if __name__ == "__main__":
    main()
