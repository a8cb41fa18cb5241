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


def loops_line() -> str:
    """Which inner loops run: the C ones (``ospace_lib._speedups``) or pure Python."""
    from ospace_lib import _compiled

    return ("inner loops: C (ospace_lib._speedups)" if _compiled.available()
            else "inner loops: pure Python (ospace_lib._speedups not built, or OSPACE_PURE_PYTHON=1)")
