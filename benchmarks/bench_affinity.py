"""Latency of the committed pair-affinity detector for robots (one frame at a time).

Target: ``ospace_lib.load(path).predict(xy, yaw)`` (or ``ospace_lib.pretrained()``) at most
5 ms for one frame on the CPU. Timed on every frame of Cocktail Party (6 people) and, for
a crowd, SALSA (18 people, reported). Exits non-zero when the target is missed.

    python benchmarks/bench_affinity.py [--model CKPT]   # default: the committed checkpoint
"""

import argparse
import sys

from _timing import loops_line, time_frames


def main():
    import ospace_lib
    from ospace_lib import load_dataset

    ap = argparse.ArgumentParser()
    ap.add_argument("--model", default=str(ospace_lib.WEIGHTS["affinity"].path))
    args = ap.parse_args()
    det = ospace_lib.load(args.model)
    print(f"model: {args.model} ({type(det).__name__}); {loops_line()}")
    cp = load_dataset("CocktailParty")
    med, p90 = time_frames(det, cp.frames)
    print(f"Cocktail Party, one frame at a time ({len(cp.frames)} frames, 6 people): "
          f"median {med:.2f} ms, p90 {p90:.2f} ms (target <= 5 ms)")
    ok = med <= 5.0
    salsa = load_dataset("SALSA")
    smed, sp90 = time_frames(det, salsa.frames[::10])
    print(f"SALSA, one frame at a time ({len(salsa.frames[::10])} frames, 18 people): "
          f"median {smed:.2f} ms, p90 {sp90:.2f} ms (reported, no target)")
    print("OK" if ok else "TARGET MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
