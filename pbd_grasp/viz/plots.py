"""Figures of the paper from logged data (matplotlib, Agg backend; no display needed)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (backend first)
import numpy as np  # noqa: E402

from pbd_grasp.infra import safefile  # noqa: E402

PAD_LABELS = ("pad f1 (normal force)", "pad f2 (normal force)", "pad f3 (normal force)")
JOINT_LABELS = ("spread", "f1", "f2", "f3")
# f1 and f2 close alike (the same preshape, the same force): wide solid under narrower dashed and
# dotted lines, so that a curve drawn on another still shows
STYLES = ({"ls": "-", "lw": 2.6, "alpha": 0.55}, {"ls": "--", "lw": 1.4}, {"ls": ":", "lw": 1.8},
          {"ls": "-.", "lw": 1.2})
CLOSURE_LABEL = "closure force (the controller's, filtered; hybrid: 0.5 f1 + 0.5 f2 + f3)"


def plot_grasp_log(path: str | Path, time_s: np.ndarray, q_rad: np.ndarray, tactile_n: np.ndarray,
                   grasp_force_n: np.ndarray | None = None, force_setpoint_n: np.ndarray | None = None,
                   contact_time_s: float | None = None, title: str = "") -> Path:
    """Fig.-7-style PNG: pad forces (+ closure force and set-point) and joint angles vs. time.

    time_s (N,) [s]; q_rad (N, 4) spread, f1, f2, f3 [rad]; tactile_n (N, 3) [N];
    grasp_force_n / force_setpoint_n (N,) [N] or None; contact_time_s marks the first contact.
    Returns the written path.
    """
    t = np.asarray(time_s) - (time_s[0] if len(time_s) else 0.0)
    fig, (ax_f, ax_q) = plt.subplots(2, 1, sharex=True, figsize=(11, 6.5))
    for i, label in enumerate(PAD_LABELS):
        ax_f.plot(t, tactile_n[:, i], label=label, **STYLES[i])
    if grasp_force_n is not None:
        ax_f.plot(t, grasp_force_n, "k", lw=1.5, label=CLOSURE_LABEL)
    if force_setpoint_n is not None:
        ax_f.plot(t, force_setpoint_n, "k--", lw=1.0, label="closure force set-point")
    ax_f.set_ylabel("force [N]")
    ax_f.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))  # beside the axes: covers no curve
    for i, label in enumerate(JOINT_LABELS):
        ax_q.plot(t, np.degrees(q_rad[:, i]), label=label, **STYLES[i])
    ax_q.set_ylabel("joint angle [deg]")
    ax_q.set_xlabel("time [s]")
    ax_q.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    if contact_time_s is not None:
        for ax in (ax_f, ax_q):
            ax.axvline(contact_time_s - (time_s[0] if len(time_s) else 0.0), color="grey", ls=":")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path = safefile.figure(fig, path, dpi=100)
    plt.close(fig)
    return path


def plot_episode(path: str | Path, log, title: str = "") -> Path:
    """plot_grasp_log of a pbd_grasp.learning.execution.EpisodeLog."""
    return plot_grasp_log(path, log.time_s, log.q_rad, log.tactile_n, log.grasp_force_n,
                          log.force_setpoint_n, log.contact_time_s, title)
