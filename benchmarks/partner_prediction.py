"""Partner-aware wrench prediction against the paper's constant one, on a fig2-style follower led by a spring partner.

Usage: python benchmarks/partner_prediction.py --json [--scenario fig2_follower] [--duration 10]

The scenario's follower (fig2_follower: critically damped, k = 50 N/m) without its scheduled pull, led instead by
the default spring partner (k_p = 200 N/m, b_p = 40 N s/m, its grip 0.4 m forward over 4 s from 1 s: the CoM comes
to rest at k_p 0.4 / (k + k_p) = 0.32 m). The same episode on ``plant=lipm`` twice: ``wpg.prediction=constant``
(the paper: the measured wrench held over the horizon) and ``wpg.prediction=partner``
(:class:`wpg.prediction.SpringPartnerPrediction`: the force the partner's spring and damper would apply as the
CoM moves, its grip held). Per case: ``peak_force_n`` and ``rms_force_n``, the peak and RMS over the episode of
the interaction force |(f^x, f^y)| [N]; ``com_overshoot_m``, how far the CoM's x goes beyond its final value [m]
(0: no overshoot); ``final_com_x_m``; ``com_lateral_rms_m``, the RMS of the CoM's y [m]; ``impedance_rms_rel``
from metrics.json; ``median_us`` / ``p99_us`` of the WPG tick.
"""

from __future__ import annotations

import numpy as np
from report import emit, parser

from sim.config import compose_run
from sim.loop import Loop
from sim.metrics import run_metrics
from sim.plant import make_plant
from wpg.mpc import WpgConfig

PREDICTIONS = ("constant", "partner")


def run(scenario: str, duration: float, prediction: str) -> dict:
    """One episode with ``prediction``: the contract's result object."""
    cfg = compose_run(
        [
            f"scenario={scenario}",
            f"scenario.duration={duration}",
            "scenario.wrenches=[]",
            "scenario.partner.kind=spring",
            "plant=lipm",
            f"wpg.prediction={prediction}",
        ]
    )
    episode = Loop(make_plant(cfg), cfg.wpg, cfg.scenario).run()
    rows = episode.rows
    force = np.linalg.norm(rows.wrench[:, :2], axis=1)
    x = rows.com[:, 0] - rows.com[0, 0]
    metrics = run_metrics(cfg, episode, "lipm")
    ticks = episode.outcome.wpg_tick_ms
    return {
        "case": f"{scenario}_{prediction}",
        "solver": cfg.wpg.solver,
        "default": prediction == WpgConfig().prediction,
        "median_us": round(ticks.quantile(0.5) * 1e3, 1),  # within sim.timing.RESOLUTION of the exact ones
        "p99_us": round(ticks.quantile(0.99) * 1e3, 1),
        "peak_force_n": round(float(force.max()), 3),
        "rms_force_n": round(float(np.sqrt(np.mean(force**2))), 3),
        "com_overshoot_m": round(float(max(0.0, x.max() - x[-1])), 4),
        "final_com_x_m": round(float(x[-1]), 4),
        "com_lateral_rms_m": round(float(np.sqrt(np.mean((rows.com[:, 1] - rows.com[0, 1]) ** 2))), 4),
        "impedance_rms_rel": metrics["impedance_rms_rel"],
        "fell": episode.outcome.fell,
    }


def main() -> None:
    args_parser = parser(__doc__)
    args_parser.add_argument("--scenario", default="fig2_follower")
    args_parser.add_argument("--duration", type=float, default=10.0)
    args = args_parser.parse_args()
    results = [run(args.scenario, args.duration, p) for p in PREDICTIONS]
    emit(
        "partner_prediction",
        results,
        args.json,
        lambda r: (
            f"{r['case']}: peak {r['peak_force_n']} N, RMS {r['rms_force_n']} N, overshoot {r['com_overshoot_m']} m, "
            f"final x {r['final_com_x_m']} m, tick median {r['median_us']} us"
        ),
    )


if __name__ == "__main__":
    main()
