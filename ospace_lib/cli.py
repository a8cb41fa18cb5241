"""Command line: ``python -m ospace_lib {fetch,predict,score,train,pretrain,reproduce,track} ...``.

Every error a user can cause (unknown dataset, unreadable file, frames missing from a
prediction file) ends the program with status 2 and one line on stderr.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

__all__ = ["main"]


class CliError(Exception):
    """An error to report in one line."""


def _load(name, angle="head", annotated_only=True):
    from .datasets import load_dataset

    return load_dataset(name, angle=angle, annotated_only=annotated_only)


def _print_notes(ds) -> None:
    """One line on stderr, after a command that succeeded, when the dataset's files have
    oddities that were kept or dropped as published (:meth:`Dataset.notes_line`)."""
    line = ds.notes_line()
    if line:
        print(line, file=sys.stderr)


def cmd_fetch(args):
    from .fetch import fetch

    for name in args.names:
        path = fetch(name)
        print(f"{name}: {path}")


def _adapt_frames(ds, spec):
    """The annotated frames ``--adapt-frames A:B`` names (a slice over the annotated frames
    in time order, whichever frames were loaded), or a one-line error."""
    from .predictions import check_frames, parse_frames

    annotated = [f for f in ds.frames if f.annotated]
    try:
        sl = check_frames(parse_frames(spec), len(annotated), "--adapt-frames", f"annotated frames of {ds.name}")
    except ValueError as e:
        raise CliError(str(e).replace("--frames", "--adapt-frames")) from None
    frames = annotated[sl]
    if not frames:
        raise CliError(f"--adapt-frames {spec} selects no frame of {ds.name} ({len(annotated)} annotated frames)")
    return frames


def cmd_predict(args):
    from .predictions import write_predictions

    _writable(args.out)
    ds = _load(args.data, args.angle, annotated_only=not args.all_frames)
    _writable(args.out, ds, args.model)
    adapt = _adapt_frames(ds, args.adapt_frames) if args.adapt_frames is not None else None
    if args.method == "gcff":
        from .baselines.gcff import GCFF

        if args.calibrate:
            raise CliError("--calibrate is for --method model (GCFF has no cut to calibrate; use --adapt-frames)")
        if args.tuned_for and adapt is None:
            raise CliError("--tuned-for picks a detector's decisions for a T; GCFF has one setting for both "
                           "(give --adapt-frames A:B to tune it for that T)")
        from .reference import FIXED_GCFF

        if adapt is not None:
            # a new room: tune from the one fixed setting (or the one given), ties towards it
            start = GCFF(stride=FIXED_GCFF["stride"] if args.stride is None else args.stride,
                         mdl=FIXED_GCFF["mdl"] if args.mdl is None else args.mdl)
            g = start.tune(adapt, T=args.tuned_for or "2/3")
            print(f"GCFF tuned on {len(adapt)} frames for T={args.tuned_for or '2/3'}: stride {g.stride} m, "
                  f"mdl {g.mdl} m²", file=sys.stderr)
            groups = _named(ds, lambda: g.predict_frames(ds.frames))
        else:
            stride = args.stride if args.stride is not None else ds.stride
            mdl = args.mdl if args.mdl is not None else ds.mdl
            if stride is None or mdl is None:
                raise CliError(f"{ds.name} has no published GCFF parameters (settings_gc.mat); give --stride and "
                               f"--mdl (in a new room, say Cocktail Party's --stride {FIXED_GCFF['stride']} "
                               f"--mdl {FIXED_GCFF['mdl']}), or --adapt-frames A:B to tune them on labelled frames")
            try:                 # a bad --stride or --mdl is the command's, not the recording's
                model = GCFF(stride=stride, mdl=mdl)
            except ValueError as e:
                raise CliError(f"--stride {stride} --mdl {mdl}: {e}") from None
            groups = _named(ds, lambda: model.predict_frames(ds.frames))
    elif args.method in ("model", "dante"):
        if not args.model:
            what = "a DANTE checkpoint (from train --method dante)" if args.method == "dante" else \
                "a checkpoint file or a pretrained name"
            raise CliError(f"--method {args.method} needs --model CKPT ({what})")
        from .registry import load_name_or_file

        det = load_name_or_file(args.model)
        if args.method == "dante":
            from .baselines.dante import DanteDetector

            if not isinstance(det, DanteDetector):
                raise CliError(f"{args.model}: --method dante needs a DANTE checkpoint (train --method dante); "
                               f"its class is {type(det).__name__} (use --method model for any detector)")
        if args.tuned_for:
            det.T = args.tuned_for
        if adapt is not None or args.calibrate:
            if not hasattr(det, "adapt"):
                raise CliError(f"{args.model}: only the pair detector (affinity) adapts to a room; "
                               f"its class is {type(det).__name__}")
            if adapt is not None and args.calibrate:
                raise CliError("give --adapt-frames (labelled frames) or --calibrate (unlabelled), not both")
            det = det.adapt(adapt) if adapt is not None else det.calibrate(ds.frames)
            how = f"adapted on {len(adapt)} frames" if adapt is not None else f"calibrated on {len(ds.frames)} unlabelled frames"
            print(f"{how}: cuts {det.thresholds_}", file=sys.stderr)
        groups = _named(ds, lambda: det.predict_frames(ds))
    else:  # argparse restricts choices
        raise CliError(f"unknown method {args.method!r}")
    write_predictions(args.out, ds.frames, groups)
    print(f"wrote {len(ds.frames)} frames to {args.out}", file=sys.stderr)
    _print_notes(ds)


def _named(ds, detect):
    """``detect()``, with a ValueError it raises (a frame with more people than a model's
    slots, wider than its canvas, positions too large for its features) reported as one
    line that names the recording; the library's own message names the frame."""
    from .checkpoint import CheckpointError
    from .datasets import DatasetError
    from .predictions import PredictionError

    try:
        return detect()
    except (CliError, DatasetError, PredictionError, CheckpointError):
        raise
    except ValueError as e:
        raise CliError(f"{ds.path or ds.name}: {e}") from None


def cmd_score(args):
    from .datasets import NoAnnotationsError
    from .predictions import parse_frames, read_predictions, score_prediction_file, stray_records

    try:
        ds = _load(args.data, args.angle)
    except NoAnnotationsError as e:
        raise CliError(f"{e.no_groups}: score compares predictions with annotated groups, so it needs them "
                       "(group_names.txt beside features.txt, or groundtruth.mat beside features.mat)") from None
    try:
        sl = parse_frames(args.frames)
    except ValueError as e:
        raise CliError(str(e)) from None
    res = score_prediction_file(ds, args.pred, sl)
    # records beyond the annotated frames are fine for unannotated frames (predict
    # --all-frames), not for frames that the recording does not have
    preds = read_predictions(args.pred)
    if stray_records(preds, ds.frames):
        stray = stray_records(preds, _load(args.data, args.angle, annotated_only=False).frames)
        if stray:
            more = f" and {len(stray) - 3} more" if len(stray) > 3 else ""
            raise CliError(f"{args.pred}: {len(stray)} record(s) of timestamps that are no frame of "
                           f"{ds.path or ds.name}, {', '.join(map(str, stray[:3]))}{more} "
                           "(predictions of another recording?)")
    print(json.dumps(res, indent=None if args.compact else 2))
    _print_notes(ds)


def _writable(path, ds=None, *more) -> Path:
    """:func:`~ospace_lib.validation.check_output_path`, its refusal as a CliError; with a
    dataset ``ds`` (and ``more`` files read), the output may not be one of its files."""
    from .validation import check_output_path

    inputs = (ds.source_files() if ds is not None else []) + [m for m in more if m]
    try:
        return check_output_path(path, inputs)
    except ValueError as e:
        raise CliError(str(e)) from None


def cmd_train(args):
    from .experiments.splits import dataset_room_image, part_frames, split_parts

    if len(args.data) != 1:
        raise CliError("training on several rooms at once is not supported yet: give one --data")
    _writable(args.out)
    ds = _load(args.data[0])
    _writable(args.out, ds)
    try:
        parts = split_parts(len(ds), args.split)
    except ValueError as e:           # the command's --split, not the recording
        raise CliError(f"--split {args.split}: {e}") from None
    train = part_frames(ds, parts["train"])
    val = part_frames(ds, parts["val"])
    if args.method == "affinity":
        _train_affinity(args, ds, train, val)
        return
    if args.method == "dante":
        from .baselines.dante import DanteDetector

        if args.weighted:
            raise CliError("--weighted is the paper model's data-imbalance experiment; DANTE has no such option")
        kw = {"seed": args.seed} | ({"max_epochs": args.epochs} if args.epochs is not None else {})
        det = DanteDetector(**kw).fit(train, val)
        det.T = args.tune_T
        det.save(args.out)
        h = det.history
        print(f"trained DANTE on {h['train_pairs']} pairs ({len(train)} frames, mirrored) in {h['seconds']:.0f} s "
              f"(epoch {h['best_epoch']} of {h['epochs']} kept, by validation {h['select']}); validation F1 "
              f"after tuning for each T: {h['val_f1_tuned']['2/3']:.3f} (T=2/3), {h['val_f1_tuned']['1']:.3f} "
              f"(T=1); predictions use T={args.tune_T}'s; wrote {args.out}")
        _print_notes(ds)
        return
    from .augment import FLIPS
    from .ospace import extent_holding
    from .train import TrainConfig, fit

    cfg = TrainConfig(seed=args.seed, weighted=args.weighted, tune_T=args.tune_T,
                      D=ds.stride if ds.stride else 0.7)
    if args.epochs is not None:
        cfg.epochs = args.epochs
    extent = extent_holding(ds.extent, ds.frames)
    if extent != ds.extent:       # a field of view that misses people (Coffee Break Seq2's)
        print(f"note: {ds.name}'s extent {ds.extent} ({ds.extent_source}) misses some of its people; "
              f"the heatmap covers {tuple(round(v, 2) for v in extent)}")
    det = fit(train, val, extent, dataset_room_image(ds, train, extent=extent), cfg, source=ds.name)
    det.save(args.out)
    h = det.history
    print(f"trained {len(train)} frames x {len(FLIPS) if cfg.flips else 1} flips in {h['seconds']:.0f} s "
          f"(best epoch {h['best_epoch']}); validation F1 after tuning for each T: "
          f"{h['val_f1_tuned']['2/3']:.3f} (T=2/3), {h['val_f1_tuned']['1']:.3f} (T=1); predictions use T={cfg.tune_T}'s; "
          f"wrote {args.out}")
    _print_notes(ds)


def _train_affinity(args, ds, train, val) -> None:
    """``train --method affinity``: the pair detector's trees on this recording's training
    frames, its cuts tuned on the validation frames."""
    import time

    from .beyond.affinity import AffinityDetector

    if args.weighted or args.epochs is not None:
        raise CliError(f"{'--weighted' if args.weighted else '--epochs'} is for the networks (paper, dante); the pair "
                       "detector's trees have neither")
    t = time.time()
    try:
        det = AffinityDetector(seed=args.seed).fit(train, val)
    except ValueError as e:
        raise CliError(f"{ds.path or ds.name}: {e}") from None
    det.T = args.tune_T
    det.save(args.out)
    h, th = det.history, det.thresholds_
    f1 = {T: h["tuning"][T][str(th[T])] for T in ("2/3", "1")}
    print(f"trained the pair detector on {h['train_pairs']} pairs ({h['train_frames']} frames) in "
          f"{time.time() - t:.0f} s; validation F1 at the tuned cuts: {f1['2/3']:.3f} (T=2/3, cut {th['2/3']:g}), "
          f"{f1['1']:.3f} (T=1, cut {th['1']:g}); predictions use T={args.tune_T}'s; wrote {args.out}")
    _print_notes(ds)


def cmd_pretrain(args):
    import hashlib

    from .experiments.beyond import build_pretrained
    from .registry import WEIGHTS

    # a new file unless told otherwise: a machine that rounds otherwise builds other bytes,
    # and the committed file would then no longer pass its registered checksum
    path = build_pretrained(_writable(args.out))
    digest, want = hashlib.sha256(path.read_bytes()).hexdigest(), WEIGHTS["affinity"].sha256
    same = "the committed detector, byte for byte" if digest == want else (
        f"not the committed file's {want[:12]}: this machine rounds floats otherwise, so its trees "
        "differ in the last digits; ospace_lib.pretrained() keeps loading the committed file")
    print(f"wrote {path}: SHA-256 {digest[:12]}, {same}", file=sys.stderr)


def cmd_reproduce(args):
    from .experiments.reproduce import reproduce

    reproduce(out=Path(args.out), quick=args.quick, beyond=not args.paper_only, dante=not args.paper_only)


def _at_least_one(text: str) -> int:
    """An argparse type: a whole number of at least 1 (argparse reports anything else as a usage error)."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {v}")
    return v


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m ospace_lib", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    f = sub.add_parser("fetch", help="download named datasets into the user cache")
    f.add_argument("names", nargs="+")
    f.set_defaults(func=cmd_fetch)

    pr = sub.add_parser("predict", help="detect groups in every annotated frame (--all-frames: every frame), "
                                        "one JSON line each")
    pr.add_argument("--method", choices=["gcff", "model", "dante"], required=True,
                    help="gcff: the graph-cut baseline; model: any checkpoint (--model); dante: a DANTE "
                         "checkpoint (--model), refused if it is another detector")
    pr.add_argument("--data", required=True, help="dataset name or folder")
    pr.add_argument("--out", required=True, help="output .jsonl file")
    pr.add_argument("--stride", type=float, help="GCFF stride in metres (default: the dataset's own)")
    pr.add_argument("--mdl", type=float, help="GCFF label cost in square metres (default: the dataset's own)")
    pr.add_argument("--model", help="--method model: a checkpoint of any detector, or a pretrained name "
                                    "(affinity, anyroom)")
    pr.add_argument("--tuned-for", choices=["2/3", "1"], default=None,
                    help="--method model: decode with the settings tuned for F1 at this T (default: the checkpoint's)")
    pr.add_argument("--angle", choices=["head", "body"], default="head", help="SALSA: which orientation")
    pr.add_argument("--adapt-frames", metavar="A:B",
                    help="a new room: adapt to the annotated frames A:B first (the pair detector: det.adapt; "
                         "GCFF: stride and mdl tuned on them, ties towards the fixed 0.7 m / 3.0 m², for --tuned-for)")
    pr.add_argument("--calibrate", action="store_true",
                    help="--method model: choose the cuts from the data's frames without their labels (det.calibrate)")
    pr.add_argument("--all-frames", action="store_true",
                    help="every frame of the data, annotated or not (a recording without annotations has no "
                         "ground-truth file)")
    pr.set_defaults(func=cmd_predict)

    s = sub.add_parser("score", help="score a prediction file with the GCFF protocol (T=2/3 and T=1)")
    s.add_argument("--data", required=True)
    s.add_argument("--pred", required=True)
    s.add_argument("--frames", help="A:B, a Python slice over the annotated frames in time order")
    s.add_argument("--angle", choices=["head", "body"], default="head")
    s.add_argument("--compact", action="store_true", help="one line of JSON")
    s.set_defaults(func=cmd_score)

    t = sub.add_parser("train", help="train the paper's o-space heatmap model, DANTE, or the pair detector")
    t.add_argument("--method", choices=["paper", "dante", "affinity"], default="paper",
                   help="paper: the o-space heatmap network (default); dante: the DANTE pair network; affinity: "
                        "the pair detector, on this recording alone")
    t.add_argument("--data", action="append", required=True, help="dataset name or folder (one)")
    t.add_argument("--split", default="seq80", help="seq80 (the paper's 80/10/10), cv5-fold<k> (ours) or "
                                                   "cv5-dante-fold<k> (DANTE's: validation around the test block)")
    t.add_argument("--out", required=True, help="checkpoint file to write")
    t.add_argument("--weighted", action="store_true", help="paper: weight multi-group frames up (data-imbalance experiment)")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--tune-T", default="2/3", choices=["2/3", "1"], help="tune decoding for F1 at this T")
    t.add_argument("--epochs", type=_at_least_one, default=None, help="maximum epochs (default: the library's)")
    t.set_defaults(func=cmd_train)

    pt = sub.add_parser("pretrain", help="rebuild the committed pair-affinity detector (under a minute)")
    pt.add_argument("--out", default="affinity.npz",
                    help="checkpoint to write (default: affinity.npz here; the committed file, "
                         "ospace_lib/pretrained/affinity.npz, is replaced only when named)")
    pt.set_defaults(func=cmd_pretrain)

    r = sub.add_parser("reproduce", help="run every experiment and write reports/",
                       description="Run every experiment into --out (results.json, results.md, preds/). "
                                   "Without --quick it also rebuilds both committed detectors: in a clone of "
                                   "the repository it replaces ospace_lib/pretrained/'s files; an installed "
                                   "package is never written into, and they go to OUT/pretrained/.")
    r.add_argument("--out", default="reports/")
    r.add_argument("--quick", action="store_true", help="short schedules (for smoke tests)")
    r.add_argument("--paper-only", action="store_true", help="skip everything beyond the paper (the pair detector, the new rooms, robustness and DANTE)")
    r.set_defaults(func=cmd_reproduce)

    from .tracking import add_parser as add_track_parser  # track: groups over time, ids and events

    add_track_parser(sub)
    return p


def _slices_joined(argv) -> list:
    """``--frames -32:`` as ``--frames=-32:``: argparse takes a value that starts with a
    dash for an option, so a slice from the end would need the ``=`` form otherwise."""
    out = []
    for a in argv:
        if out and out[-1] in ("--frames", "--adapt-frames") and a.startswith("-") and ":" in a:
            out[-1] = f"{out[-1]}={a}"
        else:
            out.append(a)
    return out


def main(argv=None) -> int:
    from .checkpoint import CheckpointError
    from .datasets import DatasetError
    from .fetch import FetchError
    from .model import MobileNetWeightsError
    from .predictions import PredictionError
    from .validation import OutputError, ParameterError

    args = build_parser().parse_args(_slices_joined(sys.argv[1:] if argv is None else argv))
    with warnings.catch_warnings():
        # a warning is one line, "warning: ...", not the library's source line that raised it
        warnings.showwarning = lambda message, category, *_a, **_k: print(
            f"warning: {message}", file=sys.stderr)
        return _run(args, DatasetError, FetchError, PredictionError, MobileNetWeightsError, CheckpointError,
                    OutputError, ParameterError)


def _run(args, *mine) -> int:
    try:
        args.func(args)
    except (CliError, *mine) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except FileNotFoundError as e:
        # the library's own (no errno) already names the file and says what is wrong with it
        print(f"error: {e}" if e.errno is None else f"error: {type(e).__name__}: {e}", file=sys.stderr)
        return 2
    except (OSError, ValueError) as e:
        print(f"error: {type(e).__name__}: {e}", file=sys.stderr)
        return 2
    return 0
