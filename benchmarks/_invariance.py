"""Scoring shared by the benchmarks that change how a frame is given, not what it shows
(the order of its people, the direction of the floor's axes): a helper module, not a
benchmark itself."""


def changed_and_f1(det, frames, variants) -> dict:
    """For the frames as given (``"as given"``) and each variant ``{name: frame -> frame}``:
    the frames whose groups (as sets of ids) differ from the frames' own, and F1 at
    T=2/3 and T=1 over all of them."""
    from ospace_lib.metrics import score_both

    truth = [f.groups for f in frames]

    def f1(groups):
        s = score_both(truth, groups)
        return [round(s["T=2/3"].f1, 3), round(s["T=1"].f1, 3)]

    base = [sorted(map(sorted, g)) for g in det.predict_frames(frames)]
    out = {"as given": {"changed": 0, "f1": f1(base)}}
    for name, change in variants.items():
        got = [sorted(map(sorted, g)) for g in det.predict_frames([change(f) for f in frames])]
        out[name] = {"changed": sum(a != b for a, b in zip(got, base)), "f1": f1(got)}
    return out


def print_row(dataset: str, n_frames: int, label: str, r: dict) -> None:
    """One line of :func:`changed_and_f1`'s numbers for a dataset and a detector."""
    cells = ", ".join(f"{k}: {v['changed']} changed, F1 {v['f1'][0]:.3f} / {v['f1'][1]:.3f}" for k, v in r.items())
    print(f"{dataset} ({n_frames} frames), {label}: {cells}", flush=True)
