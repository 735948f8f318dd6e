"""`pbd-grasp view BAG --png OUT`: one frame of a recorded grasp as the Foxglove layout shows it
(config/foxglove_layout.json), rendered here without Foxglove: the 3-D scene of /scene/markers (drawn
by MuJoCo's renderer from the markers in the bag, accumulated in log order as a viewer does, DELETEs
included), the camera image, the pad forces with the closure force against its set-point (Fig. 7) and
the joint angles, with a line at the frame's time. The frame: the last markers of a grasp (those
with a plan's approach) at or before --time [s] after the first such markers (default: the last);
a bag of `pbd-grasp best-grasps` shows one grasp per second.
"""
from __future__ import annotations

from pathlib import Path

from pbd_grasp.infra import argtypes as _args
from pbd_grasp.infra import safefile


def register(subparsers) -> None:
    p = subparsers.add_parser("view", help="render one frame of a bag like the Foxglove layout (PNG)",
                              description=__doc__)
    p.add_argument("bag", type=_args.in_dir, help="bag folder (e.g. out/demo-.../bag)")
    p.add_argument("--png", type=_args.out_file, required=True, help="output PNG")
    p.add_argument("--time", type=_args.number(0.0, 86_400.0), default=None,
                   help="simulated time of the frame [s] (default: the end)")
    p.add_argument("--width", type=_args.count(64, 8192), default=1600, help="image width [px]")
    p.set_defaults(func=run)


def frame(bag: Path, time_s: float | None) -> dict:
    """The markers a viewer shows at the chosen frame (list), its stamp [s], the last camera image
    (H, W, 3) uint8 before it (or None) and the target object's name."""
    import numpy as np

    from pbd_grasp.viz.demo_outputs import open_bag
    from pbd_grasp.viz.markers import ADD
    from pbd_grasp.vocabulary import S_PER_NS, stamp_ns

    shown: dict = {}
    chosen, image, target, stamp, first = None, None, "", 0.0, None
    with open_bag(bag) as reader:
        topics = {c.topic for c in reader.connections}
        wanted = [c for c in reader.connections if c.topic in ("/scene/markers", "/camera/image_raw", "/hand/episode")]
        for connection, _, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, connection.msgtype)
            if connection.topic == "/hand/episode":
                target = msg.object_name
            elif connection.topic == "/camera/image_raw":
                image = np.frombuffer(bytes(msg.data), np.uint8).reshape(msg.height, msg.width, 3)
            elif msg.markers:
                episode = any(m.ns == "plan/approach" for m in msg.markers)
                t = stamp_ns(msg.markers[0].header.stamp) * S_PER_NS
                if episode and first is None:
                    first = t
                t -= first or 0.0
                if chosen is not None and (not episode or (time_s is not None and t > time_s)):
                    continue
                for m in msg.markers:
                    shown[(m.ns, m.id)] = m if m.action == ADD else None
                if episode:
                    chosen, stamp = dict(shown), t
    if chosen is None:
        raise ValueError(f"{bag}: no /scene/markers of a grasp episode")
    markers = [m for m in chosen.values() if m is not None]
    target = target or next((m.ns.split("/", 1)[1] for m in markers if m.ns.startswith("object/")), "")
    return {"markers": markers, "time_s": stamp, "image": image, "target": target, "topics": topics}


def run(args) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from pbd_grasp.viz.demo_outputs import grasp_log
    from pbd_grasp.viz.render import render_markers

    shot = frame(args.bag, args.time)
    centre = next((m.pose.position for m in shot["markers"] if m.ns == f"object/{shot['target']}"), None)
    lookat = (centre.x, centre.y, centre.z) if centre is not None else (0.0, 0.0, 0.8)
    scene = render_markers(shot["markers"], 960, 720, lookat=lookat)
    empty = {k: np.zeros((0, n)) if n else np.zeros(0) for k, n in (
        ("time_s", 0), ("q_rad", 4), ("tactile_n", 3), ("status_time_s", 0), ("grasp_force_n", 0),
        ("force_setpoint_n", 0))}
    log = grasp_log(args.bag) if "/hand/joint_states" in shot["topics"] else empty
    fig = plt.figure(figsize=(args.width / 100, args.width / 160), dpi=100)
    grid = fig.add_gridspec(3, 2, width_ratios=[1.35, 1.0])
    ax = fig.add_subplot(grid[:, 0])
    ax.imshow(scene)
    ax.set_title(f"3D: /scene/markers at t = {shot['time_s']:.3f} s (rendered from the bag's markers)", fontsize=9)
    ax.axis("off")
    ax = fig.add_subplot(grid[0, 1])
    if shot["image"] is not None:
        ax.imshow(shot["image"])
    ax.set_title("/camera/image_raw", fontsize=9)
    ax.axis("off")
    t = log["time_s"]
    ax = fig.add_subplot(grid[1, 1])
    for i in range(log["tactile_n"].shape[1]):
        ax.plot(t, log["tactile_n"][:, i], linewidth=1, label=f"pad f{i + 1} [N]")
    ax.plot(log["status_time_s"], log["grasp_force_n"], "k", linewidth=1.5, label="closure force [N]")
    ax.plot(log["status_time_s"], log["force_setpoint_n"], "k--", linewidth=1, label="set-point [N]")
    ax.set_title("pad forces, closure force vs set-point (Fig. 7)", fontsize=9)
    ax = [ax, fig.add_subplot(grid[2, 1], sharex=ax)]
    ax[1].plot(t, np.degrees(log["q_rad"]), linewidth=1)
    ax[1].legend(["spread", "f1", "f2", "f3"], fontsize=7, loc="upper left")
    ax[1].set_title("joint angles [deg]", fontsize=9)
    ax[1].set_xlabel("simulated time [s]")
    ax[0].legend(fontsize=7, loc="upper left")
    for a in ax:
        a.axvline(shot["time_s"], color="r", linewidth=0.8)
        a.tick_params(labelsize=7)
    fig.tight_layout()
    safefile.figure(fig, args.png)
    plt.close(fig)
    print(f"{args.png}: {len(shot['markers'])} markers at t = {shot['time_s']:.3f} s")
    return 0
