"""`pbd-grasp make-bags`: record the sample demonstrations in bags/ (one per human grasp type)."""
from __future__ import annotations

import shutil
import sys

from pbd_grasp.infra import argtypes as _args
from pbd_grasp.parameters.recorder import NOT_RECORDED

# Which object the teacher moves for each human grasp type in the sample bags (a plausible pairing).
SAMPLE_OBJECTS = {
    "large_diameter": "bottle", "small_diameter": "bottle", "medium_wrap": "mug", "adducted_thumb": "rice_box",
    "thumb_4_finger": "rice_box", "thumb_index_finger": "zip_disc_box", "power_sphere": "orange",
    "precision_disk": "zip_disc_box", "precision_sphere": "orange", "tripod": "mug",
}
# The sample bags keep the teacher's side and the vision; the 1 kHz robot topics are not in them.
RECORDER_EXCLUDE = rf"/hand/.*|/clock|/controller/.*|/diagnostics|/rosout|/parameter_events|{NOT_RECORDED}"


def register(subparsers) -> None:
    parser = subparsers.add_parser("make-bags", help="record the sample demonstration bags (bags/)",
                                   description="Run the teacher's part of the demo once per human grasp "
                                               "type and keep each recording as bags/<grasp_type>/.")
    parser.add_argument("--out", type=_args.out_dir, default=None,
                        help="folder for the bags (default: the package's bags/)")
    parser.add_argument("--grasps", nargs="*", default=sorted(SAMPLE_OBJECTS), choices=sorted(SAMPLE_OBJECTS),
                        help="grasp types to record")
    parser.add_argument("--demonstrator", type=_args.seed, default=None,
                        help="demonstrator index (default config/demo.yaml)")
    parser.set_defaults(func=run)


def run(args) -> int:
    from pbd_grasp.graph.demo import DemoOptions, run_demo
    from pbd_grasp.graph.processes import NodeDied
    from pbd_grasp.infra.resources import share_path

    out = args.out or share_path("bags")
    out.mkdir(parents=True, exist_ok=True)
    for grasp in args.grasps:
        if grasp not in SAMPLE_OBJECTS:
            print(f"make-bags: unknown grasp type '{grasp}'; known: {sorted(SAMPLE_OBJECTS)}", file=sys.stderr)
            return 2
        work = out / f".{grasp}.work"
        shutil.rmtree(work, ignore_errors=True)
        opts = DemoOptions(object_name=SAMPLE_OBJECTS[grasp], grasp_type=grasp, demonstrator=args.demonstrator,
                           out_dir=work, progress=lambda line: print(f"  {line}", flush=True),
                           alarm=lambda text: print(f"make-bags: {grasp}: {text}", file=sys.stderr, flush=True))
        print(f"make-bags: {grasp} on the {SAMPLE_OBJECTS[grasp]}", flush=True)
        try:
            run_demo(opts, execute_grasp=False, recorder_params={"exclude_regex": RECORDER_EXCLUDE})
        except NodeDied:  # said when it was noticed (alarm)
            return 1
        except (RuntimeError, TimeoutError) as exc:
            print(f"make-bags: {grasp}: {exc}", file=sys.stderr)
            return 1
        target = out / grasp
        shutil.rmtree(target, ignore_errors=True)
        (work / "bag").rename(target)
        shutil.rmtree(work, ignore_errors=True)
        size = sum(f.stat().st_size for f in target.iterdir()) / 1e6
        print(f"make-bags: wrote {target} ({size:.2f} MB)", flush=True)
    return 0
