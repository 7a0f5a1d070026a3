"""Headless matplotlib figures of an episode, in the spirit of the paper's Fig. 1 (CoM, ZMP, wrench) and, for the
collaboration scenarios, of its Fig. 2, 3 and 5 (interaction force, CoM against the follower's analytic response
or the leader's reference, the wrench reference)."""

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


def _fall(axes, fall_time: float | None) -> None:
    """A red vertical line at the fall [s], labelled."""
    if fall_time is None:
        return
    for ax in axes:
        ax.axvline(fall_time, color="tab:red", lw=1.5, ls="-", label=f"fall ({fall_time:.2f} s)")


def plot_episode(
    rows: Rows,
    folder: Path,
    title: str,
    impedance=None,
    switch_time: float | None = None,
    fall_time: float | None = None,
) -> list[Path]:
    """Write ``com_zmp.png`` (CoM, measured and planned ZMP, footsteps; x and y over time),
    ``wrench.png`` (applied force and torque) and, for a follower (``impedance`` given) or a leader,
    ``collaboration.png`` (:func:`plot_collaboration`) into ``folder``; returns the paths. A fall at
    ``fall_time`` [s] is marked on every axis."""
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
    _fall(axes, fall_time)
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
    _fall((ax_f, ax_n), fall_time)
    for ax in (ax_f, ax_n):
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    fig.suptitle(f"{title}: external wrench at the CoM")
    fig.tight_layout()
    paths.append(folder / "wrench.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    if impedance is not None or np.isfinite(rows.com_reference[:, 0]).any():
        paths.append(plot_collaboration(rows, folder / "collaboration.png", title, impedance, switch_time))
    return paths


def plot_collaboration(rows: Rows, path: Path, title: str, impedance=None, switch_time: float | None = None) -> Path:
    """Fig. 2 / 3 / 5 of the paper: the measured interaction force; the CoM's x position and velocity against the
    follower's analytic response to that force (eq. 22, ``impedance`` given, until ``switch_time``) and the
    leader's reference; its y against the reference (the leader's sway); the wrench reference (eq. 27-30)."""
    from .metrics import impedance_response

    t = rows.t
    displacement = rows.com[:, :2] - rows.com[0, :2]
    fig, axes = plt.subplots(5, 1, figsize=(9, 11), sharex=True)
    ax_f, ax_x, ax_v, ax_y, ax_w = axes
    for i, c in enumerate("xy"):
        ax_f.plot(t, rows.wrench[:, i], label=f"f^{c} (measured)")
    ax_x.plot(t, displacement[:, 0], color="tab:orange", label="CoM x - initial")
    ax_v.plot(t, rows.com_velocity[:, 0], color="tab:orange", label="CoM x'")
    ax_y.plot(t, displacement[:, 1], color="tab:orange", label="CoM y - initial")
    if impedance is not None:
        follower = t < (np.inf if switch_time is None else switch_time)
        x, v = impedance_response(t[follower], rows.wrench[follower, :2], impedance)
        label = f"m x'' + b x' + k x = f (m {impedance.mass:g}, b {impedance.b:.3g}, k {impedance.stiffness:g})"
        ax_x.plot(t[follower], x[:, 0], color="k", ls="--", lw=1, label=label)
        ax_v.plot(t[follower], v[:, 0], color="k", ls="--", lw=1, label="analytic response")
    leader = np.isfinite(rows.com_reference[:, 0])
    if leader.any():
        ref = rows.com_reference[leader] - rows.com[0, :2]
        ax_x.plot(t[leader], ref[:, 0], color="tab:blue", ls="--", lw=1, label="leader reference")
        ax_v.plot(t[leader], np.gradient(ref[:, 0], t[leader]), color="tab:blue", ls="--", lw=1, label="reference")
        ax_y.plot(t[leader], ref[:, 1], color="tab:blue", ls="--", lw=1, label="leader reference")
    if np.isfinite(rows.wrench_reference).any():
        for i, name in ((0, "f^x"), (1, "f^y"), (3, "n^x"), (4, "n^y")):
            ax_w.plot(t, rows.wrench_reference[:, i], label=name)
    else:  # a follower (or the standard WPG) plans no wrench: say so instead of an empty panel
        ax_w.text(
            0.5,
            0.5,
            "no wrench reference (the wrench is measured, not planned)",
            ha="center",
            va="center",
            transform=ax_w.transAxes,
            color="0.4",
        )
    for ax, unit in zip(axes, ("force [N]", "x [m]", "x' [m/s]", "y [m]", "wrench ref. [N, N m]"), strict=True):
        if switch_time is not None:
            ax.axvline(switch_time, color="0.4", ls=":", lw=1)
        ax.set_ylabel(unit)
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="best", fontsize=7)
    ax_w.set_xlabel("time [s]")
    fig.suptitle(f"{title}: interaction" + ("" if switch_time is None else f" (switch at {switch_time:.1f} s)"))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
