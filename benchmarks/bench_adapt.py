"""Time to adapt the committed pair detector to a new room, on one core.

Target: ``ospace_lib.pretrained().adapt(frames)`` at most 10 s for 20 labelled frames
(pair features, the per-room calibration and the cut sweep included), and the same
adapted detector twice (deterministic). Timed on the first 20 annotated frames of each
dataset (SALSA's are the crowd: 18 people, 153 pairs a frame); ``calibrate`` (label-free,
on the same frames) and ``GCFF.tune`` are reported beside it. Exits non-zero when the
target is missed.

    OMP_NUM_THREADS=1 python benchmarks/bench_adapt.py
"""

import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core, before numpy loads


def main():
    import argparse

    argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter).parse_args()
    import ospace_lib
    from ospace_lib import GCFF, load_dataset
    from ospace_lib.reference import FIXED_GCFF

    det = ospace_lib.pretrained()
    worst = 0.0
    ok = True
    for name in ("CocktailParty", "CoffeeBreak/Seq1", "CoffeeBreak/Seq2", "SALSA"):
        frames = load_dataset(name).frames[:20]
        t = time.perf_counter()
        a = det.adapt(frames)
        ta = time.perf_counter() - t
        b = det.adapt(frames)
        same = a.thresholds_ == b.thresholds_ and a.calibration_ == b.calibration_
        t = time.perf_counter()
        det.calibrate(frames)
        tc = time.perf_counter() - t
        t = time.perf_counter()
        GCFF(**FIXED_GCFF).tune(frames)
        tg = time.perf_counter() - t
        people = max(f.n_people for f in frames)
        print(f"{name:17s} 20 frames, up to {people:2d} people: adapt {ta:5.2f} s (deterministic: {same}), "
              f"calibrate {tc:5.2f} s, GCFF.tune {tg:5.2f} s")
        worst = max(worst, ta)
        ok &= same
    ok &= worst <= 10.0
    print(f"slowest adapt {worst:.2f} s (target <= 10 s) -> " + ("OK" if ok else "TARGET MISSED"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
