"""Wall time of the paper's 20 s run at 10 kHz, and the controller's µs per call (medians).

    python benchmarks/bench_paper.py [--duration 20] [--repeat 5]

The same numbers, with the other arms and the NumPy port beside them, come from `nasmc bench`.
"""

from __future__ import annotations

import argparse
import statistics
import time

from nasmc import paper


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=paper.DURATION, help="simulated time [s]")
    parser.add_argument("--repeat", type=int, default=5, help="runs; the median is reported")
    args = parser.parse_args()
    paper.run(duration=0.1)  # warm-up
    walls, per_call = [], []
    for _ in range(args.repeat):
        start = time.perf_counter()
        result = paper.run(duration=args.duration)
        walls.append(time.perf_counter() - start)
        per_call.append(result.meta["timing"]["median_us_per_call"])
    wall = statistics.median(walls)
    print(
        f"paper run, {args.duration:g} s at 10 kHz: median wall time {wall:.3f} s over {args.repeat} runs "
        f"({args.duration / wall:.2f}× real time, {wall / result.steps * 1e6:.2f} µs per step)"
    )
    print(f"controller: median {statistics.median(per_call):.2f} µs per call (the paper's Table 3: 6.2 µs)")


if __name__ == "__main__":
    main()
