"""Timing shared by the benchmark scripts (a helper module, not a benchmark itself)."""

import statistics
import time


def time_frames(det, frames):
    """Median and 90th percentile (ms) of ``det.predict`` one frame at a time, after one warm-up call."""
    det.predict(frames[0].xy, frames[0].yaw)  # warm up
    ms = []
    for f in frames:
        t = time.perf_counter()
        det.predict(f.xy, f.yaw)
        ms.append((time.perf_counter() - t) * 1e3)
    return statistics.median(ms), sorted(ms)[int(0.9 * len(ms))]
