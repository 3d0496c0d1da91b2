"""The Python side of `cargo bench -p armctl-python`: times cfg.solve per
call and solve_many per target on the targets the Rust side wrote, and
prints the figures as one JSON object."""

import json
import sys
import time

import numpy as np

import armctl

RUNS = 3


def fastest(work: "object") -> float:
    """The fastest of three runs, seconds."""
    assert callable(work)
    best = float("inf")
    for _ in range(RUNS):
        t0 = time.perf_counter()
        work()
        best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    config, path = sys.argv[1], sys.argv[2]
    cfg = armctl.Config.load(config)
    targets = np.loadtxt(path, ndmin=2)
    n = len(targets)
    rows = [tuple(t) for t in targets]
    cfg.solve(rows[0])

    def singles() -> None:
        for t in rows:
            cfg.solve(t)

    def batch() -> None:
        cfg.solve_many(targets)

    many = cfg.solve_many(targets)
    print(
        json.dumps(
            {
                "targets": n,
                "solve_us": fastest(singles) / n * 1e6,
                "solve_many_us": fastest(batch) / n * 1e6,
                "solve_many_reached": float(np.mean(many.reached)),
                "python": sys.version.split()[0],
                "numpy": np.__version__,
            }
        )
    )


if __name__ == "__main__":
    main()
