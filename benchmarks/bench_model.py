"""Training time and prediction latency of the paper's model on Cocktail Party.

Targets (issue: the paper's pipeline): training with the command line's defaults within
3 minutes on the 2-core CPU; prediction (network + decoding) at most 2 ms a frame in
batch and 10 ms for one frame. Exits non-zero when a target is missed.

    python benchmarks/bench_model.py [--model CKPT]   # --model: skip training, time that checkpoint
    python benchmarks/bench_model.py --pretrained     # the committed any-room heatmap detector: one frame <= 5 ms
"""

import argparse
import statistics
import sys
import time

import torch


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--model")
    ap.add_argument("--pretrained", action="store_true")
    args = ap.parse_args()

    from ospace_lib.datasets import load_dataset, seq_split
    import ospace_lib
    from ospace_lib.experiments.splits import dataset_room_image
    from ospace_lib.train import TrainConfig, fit

    ds = load_dataset("CocktailParty")
    sp = seq_split(len(ds))
    train, val = ds.frames[sp["train"]], ds.frames[sp["val"]]
    ok = True
    print(f"torch threads: {torch.get_num_threads()}")
    single_target = 10.0
    if args.pretrained:
        det = ospace_lib.pretrained("anyroom")
        single_target = 5.0
    elif args.model:
        det = ospace_lib.load(args.model)
    else:
        t = time.perf_counter()
        det = fit(train, val, ds.extent, dataset_room_image(ds, train), TrainConfig(D=ds.stride), progress=False)
        secs = time.perf_counter() - t
        print(f"training, CLI defaults ({len(train)} frames x 4 flips, stopped at epoch "
              f"{len(det.history['train_loss'])}): {secs:.1f} s (target <= 180 s)")
        ok &= secs <= 180

    frames = ds.frames
    det.predict_frames(frames[:8])  # warm up
    reps = []
    for _ in range(3):
        t = time.perf_counter()
        det.predict_frames(frames)
        reps.append((time.perf_counter() - t) / len(frames) * 1e3)
    batch_ms = min(reps)
    print(f"prediction in batch (network + decoding), {len(frames)} frames: {batch_ms:.2f} ms/frame (target <= 2 ms)")
    ok &= batch_ms <= 2.0

    single = []
    for f in frames:
        t = time.perf_counter()
        det.predict(f.xy, f.yaw)
        single.append((time.perf_counter() - t) * 1e3)
    med = statistics.median(single)
    p90 = sorted(single)[int(0.9 * len(single))]
    print(f"one frame at a time (GroupDetector.predict): median {med:.2f} ms, p90 {p90:.2f} ms "
          f"(target <= {single_target:g} ms)")
    ok &= med <= single_target
    print("OK" if ok else "TARGET MISSED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
