"""Headless matplotlib figures of an episode, in the spirit of the paper's Fig. 1."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .plant import SIDES, Rows  # noqa: E402


def _feet(ax, rows: Rows, axis: int) -> None:
    """Footstep positions along ``axis`` while each sole is on the ground (grey steps)."""
    for i, side in enumerate(SIDES):
        values = np.where(rows.contact[:, i], rows.feet[:, i, axis], np.nan)
        ax.plot(
            rows.t,
            values,
            color="0.6",
            lw=3,
            alpha=0.6,
            label="footsteps" if i == 0 else None,
            solid_capstyle="butt",
        )
        del side


def plot_episode(rows: Rows, folder: Path, title: str) -> list[Path]:
    """Write ``com_zmp.png`` (CoM, measured and planned ZMP, footsteps; x and y over time) and
    ``wrench.png`` (applied force and torque) into ``folder``; returns the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for axis, ax in enumerate(axes):
        name = "xy"[axis]
        _feet(ax, rows, axis)
        ax.plot(rows.t, rows.com[:, axis], color="tab:orange", label="CoM")
        ax.plot(rows.t, rows.zmp_measured[:, axis], color="tab:green", lw=1, label="ZMP (measured)")
        ax.plot(rows.t, rows.zmp_planned[:, axis], color="tab:blue", lw=1, ls="--", label="ZMP (planned)")
        ax.set_ylabel(f"{name} [m]")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(title)
    fig.tight_layout()
    paths.append(folder / "com_zmp.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

    fig, (ax_f, ax_n) = plt.subplots(2, 1, figsize=(9, 4.5), sharex=True)
    for i, c in enumerate("xyz"):
        ax_f.plot(rows.t, rows.wrench[:, i], label=f"f^{c}")
        ax_n.plot(rows.t, rows.wrench[:, 3 + i], label=f"n^{c}")
    ax_f.set_ylabel("force [N]")
    ax_n.set_ylabel("torque [N m]")
    ax_n.set_xlabel("time [s]")
    for ax in (ax_f, ax_n):
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    fig.suptitle(f"{title}: external wrench at the CoM")
    fig.tight_layout()
    paths.append(folder / "wrench.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths
