"""Figs. 7, 2 and 6 as measurements: whether the finger angles converge, a centering run and a
sliding grasp, each in one 5-s dynamic episode under the hybrid controller (in this process).

- Fig. 7 (`fig7_convergence.png`): the paper's joint angles approach each other during the grasp. The
  controller's centering row (x3 = (q1 + q2) / 2 - q3) and stability row (x4 = q1 - q2) are position
  controlled toward 0 with the gains D[2], D[3] [N m/rad]; a gap |x3| of 0.1 rad gives D[2] x 0.1 N m at
  the fingers, which has to slide the box on the table (friction 0.3) before the angles can meet. The
  third best approach (the paper's) runs with the default gains and with the centering and
  stability gains raised (`--gain-factor`), and the gap between the fingers is measured over time.
- Fig. 2 (`fig2_centering.png`): the box displaced sideways (`--offset-mm`) from where the hand plans
  it, so that the fingers touch one side first: the box's position and the centering offset over
  time with both gain settings, and the hand before and after.
- Fig. 6 (`fig6_sliding.png`): the paper's box slides on the low-friction proximal links until it
  reaches the high-friction pads. Among the top approaches the one whose box moves farthest while in
  hand: which links touch it over time and how far it moved, with snapshots.
"""
from __future__ import annotations

import math

import numpy as np

from pbd_grasp.experiments import common
from pbd_grasp.infra import argtypes as _args
from pbd_grasp.planning import experience
from pbd_grasp.vocabulary import DYNAMIC, ObjectPlacement, TablePose

NAME = "dynamics-figures"
OBJECT, GRASP, VARIANT = "rice_box", "two_finger_thumb", "detailed"
SNAPSHOT_PX = (320, 240)
SETTLE_WINDOW_S = 0.5  # the gap's final value: its mean over the episode's last half second


def add_arguments(p) -> None:
    common.add_common_arguments(p)
    p.add_argument("--gain-factor", type=_args.number(1.0, 100.0), nargs="+", default=[4.0, 10.0],
                   help="factors on the centering and stability gains of the settings beside the default")
    p.add_argument("--offset-mm", type=_args.number(0.0, 50.0), default=15.0,
                   help="Fig. 2: sideways displacement of the box from its believed position [mm]")
    p.add_argument("--top", type=_args.count(1, 100), default=10, help="Fig. 6: approaches searched for sliding")


def episode(best: dict, gains, error: TablePose = TablePose(0.0, 0.0, 0.0), snapshots: bool = False) -> dict:
    """One dynamic episode of `best` with controller gains `gains` (4,) and the box displaced by
    `error` from where the hand plans it. Returns the EpisodeLog ('log'), the outcome, per 10 ms
    the box's (x, y) [m] and the touching hand links, and (snapshots) the hand after the approach and
    at the end."""
    from pbd_grasp.experiments.figures import plan_of, simulator
    from pbd_grasp.learning.execution import approach_object, run_episode
    from pbd_grasp.learning.sweep import barrett_scheme
    from pbd_grasp.parameters.hybrid_controller import configured_law

    scheme = barrett_scheme(GRASP)
    plan = plan_of(best, OBJECT, GRASP, scheme)
    displaced = [ObjectPlacement(OBJECT, TablePose(-error.x, -error.y, 0.0))]  # believed at the origin
    sim = simulator(OBJECT, VARIANT)
    start_png = None
    if snapshots:
        sim.reset(displaced, VARIANT, OBJECT)
        approach_object(sim, plan)
        start_png = sim.snapshot(*SNAPSHOT_PX)
    sim.reset(displaced, VARIANT, OBJECT)
    params = configured_law("hybrid") | {"gains": [float(g) for g in gains]}  # the hybrid law's D
    track = {"t": [], "xy": [], "links": []}

    def watch(t, controller, state, s):
        pose = s.object_pose(OBJECT)
        track["t"].append(t)
        track["xy"].append((pose.x, pose.y))
        track["links"].append(tuple(sorted(set(s.contacts().bodies))))
    outcome, log = run_episode(sim, plan, params=params, record=True, watch=watch)
    return {"log": log, "outcome": outcome, "t": np.array(track["t"]), "xy": np.array(track["xy"]),
            "links": track["links"], "start": start_png, "end": sim.snapshot(*SNAPSHOT_PX) if snapshots else None}


def gaps_deg(log) -> dict[str, np.ndarray]:
    """The finger-angle gaps of an EpisodeLog [deg], each (N,): 'centering' (q1 + q2) / 2 - q3,
    'stability' q1 - q2 and 'spread' max - min of the three proximal angles."""
    q = np.degrees(log.q_rad[:, 1:])
    return {"centering": 0.5 * (q[:, 0] + q[:, 1]) - q[:, 2], "stability": q[:, 0] - q[:, 1],
            "spread": q.max(axis=1) - q.min(axis=1)}


def final(values: np.ndarray, time_s: np.ndarray) -> float:
    """Mean of `values` over the last SETTLE_WINDOW_S of the episode."""
    late = time_s >= time_s[-1] - SETTLE_WINDOW_S
    return float(np.mean(values[late]))


def convergence(best: dict, settings: dict[str, np.ndarray], path) -> list[dict]:
    """Fig. 7: the gaps over time for each gain setting (name -> gains (4,)); the figure at `path`."""
    fig = common.figure(figsize=(4.5 * len(settings), 6.5))
    axes = fig.subplots(2, len(settings), sharex=True, squeeze=False)
    out = []
    for col, (name, gains) in enumerate(settings.items()):
        e = episode(best, gains)
        log = e["log"]
        t = log.time_s - log.time_s[0]
        g = gaps_deg(log)
        for i, joint in enumerate(("f1", "f2", "f3")):
            axes[0, col].plot(t, np.degrees(log.q_rad[:, 1 + i]), lw=1, label=joint)
        axes[0, col].set_title(f"{name}: D = {', '.join(f'{v:g}' for v in gains)}\n{e['outcome'].outcome}",
                               fontsize=8)
        axes[0, col].set_ylabel("proximal angle [deg]")
        axes[0, col].legend(fontsize=7)
        for key, style in (("centering", "-"), ("stability", "--"), ("spread", ":")):
            axes[1, col].plot(t, g[key], style, lw=1, label=key)
        axes[1, col].set(xlabel="time [s]", ylabel="gap [deg]")
        axes[1, col].axhline(0, color="k", lw=0.5)
        axes[1, col].legend(fontsize=7)
        moved = float(1000 * np.linalg.norm(e["xy"][-1] - e["xy"][0])) if len(e["xy"]) else 0.0
        out.append({"setting": name, "gains": [float(v) for v in gains], "outcome": e["outcome"].outcome,
                    "volume_l1": e["outcome"].volume_l1, "box_moved_mm": moved,
                    **{f"final_{k}_deg": final(v, t) for k, v in g.items()},
                    **{f"max_{k}_deg": float(np.max(np.abs(v))) for k, v in g.items()}})
    fig.suptitle("Fig. 7: finger angles and their gaps, third best approach (rice box, two-finger thumb)", fontsize=9)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    return out


def centering(best: dict, settings: dict[str, np.ndarray], offset_m: float, path) -> list[dict]:
    """Fig. 2: the box displaced sideways by `offset_m` (along the palm's F1/F2-F3 axis: both signs of
    x and y tried, the largest centering offset kept); its motion and the centering gap over time."""
    fig = common.figure(figsize=(5.5 + 2.8 * len(settings), 6.5))
    grid = fig.add_gridspec(2, 2 + len(settings))
    ax_x, ax_g = fig.add_subplot(grid[0, :2]), fig.add_subplot(grid[1, :2])
    out = []
    candidates = [TablePose(s * offset_m, 0.0, 0.0) for s in (1, -1)] + [TablePose(0.0, s * offset_m, 0.0)
                                                                        for s in (1, -1)]
    names = list(settings)
    runs = [(error, episode(best, settings[names[0]], error, snapshots=True)) for error in candidates]
    # the displacement the controller has to centre: the one with the largest centering gap in the first half
    def early_gap(run) -> float:
        g = gaps_deg(run[1]["log"])["centering"]
        return float(np.abs(g[: len(g) // 2]).max())
    error, e = max(runs, key=early_gap)
    first = {names[0]: e}
    first.update({name: episode(best, settings[name], error, snapshots=True) for name in names[1:]})
    for name, e in first.items():
        log = e["log"]
        t = log.time_s - log.time_s[0]
        g = gaps_deg(log)["centering"]
        d = 1000 * np.linalg.norm(e["xy"] - e["xy"][0], axis=1)
        ax_x.plot(e["t"], d, label=f"{name}: box displacement")
        ax_g.plot(t, g, label=f"{name}: centering gap")
        out.append({"setting": name, "error_mm": (1000 * error.x, 1000 * error.y), "outcome": e["outcome"].outcome,
                    "box_moved_mm": float(d[-1]) if len(d) else 0.0, "final_centering_deg": final(g, t),
                    "max_centering_deg": float(np.max(np.abs(g)))})
    ax_x.set(ylabel="box moved [mm]", title=f"Fig. 2: box {1000 * offset_m:g} mm off where the hand plans it")
    ax_g.set(xlabel="time [s]", ylabel="(q1 + q2) / 2 - q3 [deg]")
    for ax in (ax_x, ax_g):
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    for col, (name, e) in enumerate(first.items()):
        for row, key in enumerate(("start", "end")):
            ax = fig.add_subplot(grid[row, 2 + col])
            ax.imshow(e[key])
            ax.set_title(f"{name}: {'after the approach' if key == 'start' else 'after 5 s'}", fontsize=8)
            ax.axis("off")
    fig.savefig(path, dpi=100, bbox_inches="tight")
    return out


def sliding(ranked: list[dict], gains: np.ndarray, path) -> dict | None:
    """Fig. 6: the approach among `ranked` whose box moves farthest after first contact; which hand
    links touch it over time, the displacement, snapshots; the figure at `path`."""
    best_run, best_moved = None, -1.0
    for rank, b in enumerate(ranked, start=1):
        e = episode(b, gains, snapshots=True)
        touching = [i for i, links in enumerate(e["links"]) if links]
        if not touching:
            continue
        xy = e["xy"][touching[0]:]
        moved = float(1000 * np.max(np.linalg.norm(xy - xy[0], axis=1)))
        if moved > best_moved:
            best_run, best_moved = (rank, b, e), moved
    if best_run is None:
        return None
    rank, b, e = best_run
    links = sorted({link for ls in e["links"] for link in ls})
    fig = common.figure(figsize=(11, 4))
    grid = fig.add_gridspec(2, 4)
    ax_l, ax_d = fig.add_subplot(grid[0, :2]), fig.add_subplot(grid[1, :2])
    for i, link in enumerate(links):
        on = [t for t, ls in zip(e["t"], e["links"]) if link in ls]
        ax_l.plot(on, np.full(len(on), i), "|", ms=6)
    ax_l.set_yticks(range(len(links)), links, fontsize=7)
    ax_l.set(title=f"Fig. 6: rank {rank} ({', '.join(f'{math.degrees(b[k]):.0f}' for k in ('theta', 'phi', 'psi'))} "
             f"deg), {e['outcome'].outcome}: links touching the box")
    ax_d.plot(e["t"], 1000 * np.linalg.norm(e["xy"] - e["xy"][0], axis=1))
    ax_d.set(xlabel="time [s]", ylabel="box moved [mm]")
    ax_d.grid(alpha=0.3)
    for col, key in enumerate(("start", "end")):
        ax = fig.add_subplot(grid[:, 2 + col])
        ax.imshow(e[key])
        ax.set_title("after the approach" if key == "start" else "after 5 s", fontsize=8)
        ax.axis("off")
    fig.savefig(path, dpi=100, bbox_inches="tight")
    first_links = next((ls for ls in e["links"] if ls), ())
    return {"rank": rank, "moved_mm": best_moved, "outcome": e["outcome"].outcome, "first_links": first_links,
            "final_links": e["links"][-1] if e["links"] else ()}


def run(args) -> dict:
    from pbd_grasp.parameters.hybrid_controller import configured_law

    ctx = common.Context(args)
    ctx.learn(OBJECT, GRASP, VARIANT, DYNAMIC)
    ranked = experience.ranked_approaches(ctx.db, OBJECT, GRASP, VARIANT, DYNAMIC, max(3, args.top))
    ctx.out.mkdir(parents=True, exist_ok=True)
    if not ranked:
        raise ValueError("the rice-box sweep has no force-closure approach to run")
    paper = ranked[min(2, len(ranked) - 1)]  # the third best, as the paper's Fig. 7 (fewer on a small grid)
    base = np.asarray(configured_law("hybrid")["gains"], dtype=float)
    settings = {"default": base}
    settings.update({f"centering and stability x{f:g}": base * np.array([1.0, 1.0, f, f]) for f in args.gain_factor})
    conv = convergence(paper, settings, ctx.out / "fig7_convergence.png")
    cent = centering(paper, settings, args.offset_mm / 1000.0, ctx.out / "fig2_centering.png")
    slide = sliding(ranked[: args.top], base, ctx.out / "fig6_sliding.png")
    rows = [["fig7", c["setting"], c["outcome"], round(c["final_centering_deg"], 2), round(c["final_stability_deg"], 2),
             round(c["final_spread_deg"], 2), round(c["box_moved_mm"], 1)] for c in conv]
    rows += [["fig2", c["setting"], c["outcome"], round(c["final_centering_deg"], 2), "", "",
              round(c["box_moved_mm"], 1)] for c in cent]
    header = ["figure", "setting", "outcome", "final_centering_deg", "final_stability_deg", "final_spread_deg",
              "box_moved_mm"]
    table = [[c["setting"], c["outcome"], f"{c['max_spread_deg']:.1f}", f"{c['final_centering_deg']:+.1f}",
              f"{c['final_stability_deg']:+.1f}", f"{c['final_spread_deg']:.1f}", f"{c['box_moved_mm']:.1f}"]
             for c in conv]
    md = ("# Figs. 7, 2 and 6: convergence, centering, sliding\n\n"
          "Fig. 7, the third best approach, 5 s under the hybrid controller; gaps [deg] between the proximal "
          f"angles: centering (q1 + q2) / 2 - q3, stability q1 - q2, spread max - min (final: the mean over the "
          f"last {SETTLE_WINDOW_S} s):\n\n"
          + common.markdown_table(["gains", "outcome", "largest spread", "final centering", "final stability",
                                   "final spread", "box moved [mm]"], table)
          + "\n![fig7_convergence.png](fig7_convergence.png)\n\n"
          + f"Fig. 2, the box {args.offset_mm:g} mm beside where the hand plans it:\n\n"
          + common.markdown_table(["gains", "displacement [mm]", "outcome", "largest centering gap", "final",
                                   "box moved [mm]"],
                                  [[c["setting"], f"({c['error_mm'][0]:+.0f}, {c['error_mm'][1]:+.0f})", c["outcome"],
                                    f"{c['max_centering_deg']:.1f}", f"{c['final_centering_deg']:+.1f}",
                                    f"{c['box_moved_mm']:.1f}"] for c in cent])
          + "\n![fig2_centering.png](fig2_centering.png)\n\n"
          + ("Fig. 6: " + (f"of the top {min(args.top, len(ranked))} approaches, rank {slide['rank']} moves its box "
                           f"farthest after the first contact, {slide['moved_mm']:.1f} mm ({slide['outcome']}); first "
                           f"touching {', '.join(slide['first_links'])}, at the end "
                           f"{', '.join(slide['final_links'])}." if slide else "no approach touched its box.")
             + "\n\n![fig6_sliding.png](fig6_sliding.png)\n"))
    csv_path = common.write_csv(ctx.out / "dynamics_figures.csv", header, rows)
    md_path = ctx.out / "dynamics_figures.md"
    md_path.write_text(md, encoding="utf-8")
    return {"csv": str(csv_path), "markdown": str(md_path), "png": str(ctx.out / "fig7_convergence.png"),
            "table": md, "convergence": conv, "centering": cent, "sliding": slide}
