"""DANTE's cost: training one fold, and predicting one frame.

Targets: training one fold of DANTE's protocol (``cv5-dante-fold1`` of Cocktail Party, the
DS_utils file: 192 training frames, mirrored, 64 validation frames) with the default
hyper-parameters in at most 60 s on a 2-core CPU; ``predict(xy, yaw)`` on one frame is
reported (median and 90th percentile over Cocktail Party's frames, and SALSA's 18-person
frames). The load average is printed beside the times: on a shared machine the same
run can take several times longer, so read the seconds per epoch with it. Exits
non-zero when the training target is missed. ``--crowd 100,200`` also times one frame
of a seeded synthetic crowd of each size and the process's peak memory after it: every
pair reads everyone else within reach (in a dense crowd, everyone), so the cost grows as P^3 and frames past ``MAX_PEOPLE`` (250)
are refused; no target is set.

    python benchmarks/bench_dante.py [--threads N] [--data NAME] [--fold K] [--crowd SIZES]
"""

import argparse
import os
import sys
import time

from _timing import time_frames


def main():
    import torch

    from ospace_lib import load_dataset
    from ospace_lib.baselines.dante import DanteDetector
    from ospace_lib.experiments.splits import part_frames, split_parts

    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=1, help="torch threads inside fit and predict (DanteDetector's "
                                                          "threads; default 1, its default; 0: torch's own)")
    ap.add_argument("--data", default="dsutils/CocktailParty")
    ap.add_argument("--fold", type=int, default=1)
    ap.add_argument("--crowd", default="", help="comma-separated crowd sizes to time one frame of (default: none)")
    args = ap.parse_args()
    threads = args.threads or None
    ds = load_dataset(args.data)
    p = split_parts(len(ds), f"cv5-dante-fold{args.fold}")
    train, val = part_frames(ds, p["train"]), part_frames(ds, p["val"])
    load0 = os.getloadavg()[0]
    t = time.perf_counter()
    det = DanteDetector(threads=threads).fit(train, val)
    sec = time.perf_counter() - t
    h = det.history
    print(f"{args.data} cv5-dante-fold{args.fold}: trained in {sec:.1f} s ({h['epochs']} epochs, "
          f"{sec / h['epochs']:.2f} s an epoch, epoch {h['best_epoch']} kept), {threads or torch.get_num_threads()} torch "
          f"thread(s), load average {load0:.1f} -> {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs (target <= 60 s)")
    med, p90 = time_frames(det, ds.frames)
    print(f"predict, one frame at a time ({len(ds.frames)} frames, 6 people): median {med:.2f} ms, p90 {p90:.2f} ms")
    try:
        salsa = load_dataset("SALSA")
    except Exception as e:  # SALSA is optional here
        print(f"SALSA not timed ({e})")
    else:
        smed, sp90 = time_frames(det, salsa.frames[::20])
        print(f"predict on SALSA ({len(salsa.frames[::20])} frames, 18 people): median {smed:.2f} ms, p90 {sp90:.2f} ms")
    if args.crowd:
        import resource

        from ospace_lib.neighbourhoods import synthetic_crowd

        for n in (int(v) for v in args.crowd.split(",")):
            xy, yaw, _ = synthetic_crowd(n, spacing=4.0, seed=0)
            t = time.perf_counter()
            det.predict(xy, yaw)
            peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
            print(f"predict on a crowd of {n}: {time.perf_counter() - t:.1f} s, peak memory so far {peak:.2f} GB")
    ok = sec <= 60.0
    print("OK" if ok else "TARGET MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
