"""The cost of the Python layer: `tips` on one record and on 10,000, and `retarget` per
frame, against the same work in Rust (the criterion benchmarks of waldo-hand and
waldo-retarget, read from target/criterion after `cargo bench`).

    cargo bench -p waldo-hand --bench kinematics -- "fk: sensors"
    cargo bench -p waldo-pipeline --bench tips
    cargo bench -p waldo-retarget --bench retarget -- "allegro_hand_right$"
    python python/bench.py

Needs the module built in release (`pip install ./python` or `maturin develop --release`).
"""

import json
import sys
import timeit
from pathlib import Path

import numpy as np

import waldo

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "fixtures"


def criterion_ns(name: str):
    """The median of a criterion benchmark (ns), or None when it has not been run."""
    for est in (ROOT / "target" / "criterion").glob("*/new/estimates.json"):
        bench = json.loads((est.parent / "benchmark.json").read_text())
        if bench.get("title") == name or bench.get("function_id") == name:
            return json.loads(est.read_text())["median"]["point_estimate"]
    return None


def best_per_call(fn, number: int, repeat: int = 7) -> float:
    """The fastest of `repeat` runs of `number` calls, per call (ns)."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e9


def main() -> int:
    rng = np.random.default_rng(1)
    # Raw sensor values spread over a glove's range, as a recording's are.
    one = rng.uniform(0.0, 1.2, 22)
    many = rng.uniform(0.0, 1.2, (10_000, 22))
    profile = waldo.HandProfile()
    waldo.tips(many, profile)

    py_one = best_per_call(lambda: waldo.tips(one, profile), 20_000)
    py_many = best_per_call(lambda: waldo.tips(many, profile), 20)
    rust_fk = criterion_ns("fk: sensors -> all five tips")
    rust_many = criterion_ns("tips of 10,000 records")

    cfg = FIXTURES / "retargeting/allegro_hand_right.yml"
    lines = (FIXTURES / "human/mediapipe_right_sequence.csv").read_text().splitlines()[1:]
    points = np.array([[float(v) for v in l.split(",")[2:5]] for l in lines]).reshape(-1, 21, 3)
    r = waldo.Retargeter(cfg, urdf_dir=FIXTURES / "robots")
    r.retarget(points)  # warm, as the Rust benchmark is
    k = [0]

    def frame():
        k[0] = (k[0] + 1) % len(points)
        r.retarget(points[k[0]])

    py_frame = best_per_call(frame, 2_000)
    rust_frame = criterion_ns("retarget one frame, allegro_hand_right")

    rows = []
    if rust_fk is not None:
        rows.append(("tips, one record (22,)", py_one, rust_fk, f"overhead {py_one - rust_fk:,.0f} ns per call"))
    else:
        rows.append(("tips, one record (22,)", py_one, None, "run the waldo-hand benchmark for the Rust figure"))
    if rust_many is not None:
        rows.append(
            ("tips, 10,000 records", py_many, rust_many, f"{(py_many / rust_many - 1) * 100:+.1f} % against the Rust loop")
        )
    else:
        rows.append(("tips, 10,000 records", py_many, None, "run the waldo-pipeline benchmark for the Rust figure"))
    if rust_frame is not None:
        rows.append(("retarget, one frame", py_frame, rust_frame, f"overhead {py_frame - rust_frame:,.0f} ns per call"))
    else:
        rows.append(("retarget, one frame", py_frame, None, "run the waldo-retarget benchmark for the Rust figure"))
    print(f"{'call':<26} {'Python':>14} {'Rust':>14}  ")
    for name, py, rust, note in rows:
        rust_s = f"{rust / 1000:,.2f} µs" if rust is not None else "-"
        print(f"{name:<26} {py / 1000:>11,.2f} µs {rust_s:>14}  {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
