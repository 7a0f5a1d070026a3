"""The WPG's QP assembly against closed-loop results recorded before it was last rewritten, and its caches
against a WPG that caches nothing.

``REFERENCE`` holds the landings (x, y, yaw) and the final CoM state of 20 s closed-loop walks on the
ideal plant, computed with the term-by-term assembly (commit 2faa400) before the parametric one; but for
``finite_linear``, re-recorded with the term-by-term assembly when the velocity reference of a finite gait
became zero after its last landing (its first 10 landings are the 2faa400 ones to 1e-13).
"""

import numpy as np
import pytest

from wpg.gait import GaitTiming
from wpg.lipm_plant import run_lipm
from wpg.mpc import WalkingPatternGenerator, WpgConfig


def ramp(full, start=1.0, duration=3.0):
    full = np.asarray(full, dtype=float)
    return lambda t: full * min(max((t - start) / duration, 0.0), 1.0)


SCENARIOS = {
    "pushed": dict(cfg={}, form="standard", cmd=(0.2, 0.0, 0.0), push=[150.0, 0, 0, 0, 0, 0]),
    "turning": dict(cfg={}, form="standard", cmd=(0.1, 0.0, 0.2), push=[0, 40.0, 0, 0, -10.0, 0]),
    "baseline_lateral": dict(cfg={}, form="baseline", cmd=(0.0, 0.1, 0.0), push=None),
    "finite_linear": dict(
        cfg=dict(gait=GaitTiming(steps=12), prediction="linear"),
        form="standard",
        cmd=(0.1, 0.0, 0.1),
        push=[20.0, -10.0, -20.0, 0, 0, 0],
    ),
}

REFERENCE = {
    "pushed": dict(
        landings=np.array(
            [
                [0.19999999999999996, -0.07500000000000001, 0.0],
                [0.4, 0.09499999999999999, 0.0],
                [0.6000000000000001, -0.07500000000000002, 0.0],
                [0.8, 0.095, 0.0],
                [1.0, -0.075, 0.0],
                [1.1472567496643498, 0.095, 0.0],
                [1.2888979164787373, -0.07500000000000001, 0.0],
                [1.4325379360722577, 0.09499999999999999, 0.0],
                [1.5753753757698465, -0.07500000000000002, 0.0],
                [1.7184700807512545, 0.095, 0.0],
                [1.861489858345567, -0.075, 0.0],
                [2.0045265979912643, 0.095, 0.0],
                [2.147561616168552, -0.075, 0.0],
                [2.290595546003671, 0.095, 0.0],
                [2.433630463179092, -0.07500000000000001, 0.0],
                [2.5766648415976907, 0.09499999999999999, 0.0],
                [2.719699461097118, -0.07500000000000004, 0.0],
                [2.8627339857701655, 0.09499999999999996, 0.0],
                [3.0057685438177115, -0.07500000000000005, 0.0],
                [3.1488030914616294, 0.09499999999999995, 0.0],
                [3.291837641835257, -0.07500000000000007, 0.0],
                [3.4348721917142515, 0.09499999999999995, 0.0],
                [3.577906741569212, -0.07500000000000007, 0.0],
                [3.720941291507409, 0.09499999999999993, 0.0],
            ]
        ),
        final=np.array(
            [
                [3.4937648028945394, 0.15327140348725757, 0.3636546943162635],
                [0.053048187161694675, -0.07466707488827488, -0.5772322959558684],
            ]
        ),
    ),
    "turning": dict(
        landings=np.array(
            [
                [0.2, -0.07500000000000001, 0.19999999999999998],
                [0.15568940806102502, 0.16782509977998314, 0.36],
                [0.32961598241646584, 0.05164760390444323, 0.52],
                [0.273467588944973, 0.2982916713405934, 0.6799999999999999],
                [0.43032337880878885, 0.20650582053120173, 0.8399999999999999],
                [0.36164531087208274, 0.4364932171664603, 0.9999999999999998],
                [0.5085703420604726, 0.35067672367866354, 1.1600000000000004],
                [0.4008737169205951, 0.5862333604714091, 1.320000000000001],
                [0.5574558654748399, 0.512428686541781, 1.4800000000000015],
                [0.3830848531637142, 0.7291318233974059, 1.6400000000000023],
                [0.5560717580072521, 0.6919243341963452, 1.8000000000000027],
                [0.3234343898774734, 0.8430201504117992, 1.9600000000000037],
                [0.49781908553597826, 0.8658353573260337, 2.120000000000004],
                [0.22908081570191485, 0.9358477760835133, 2.2800000000000047],
                [0.3877392212904927, 1.0120070787293831, 2.4400000000000057],
                [0.11064074628889752, 0.9939540947591039, 2.6000000000000063],
                [0.23725841570252232, 1.1161734812415254, 2.760000000000007],
                [-0.02009323479136183, 1.0118739540175246, 2.920000000000008],
                [0.06165414946607149, 1.167717811702039, 3.0800000000000085],
                [-0.14982401449702695, 0.987758686082395, 3.240000000000009],
                [-0.1212502001288899, 1.1614061463624046, 3.40000000000001],
                [-0.26538364665215686, 0.924058635805426, 3.5600000000000116],
                [-0.2928840103543889, 1.0978793414423123, 3.720000000000013],
                [-0.35503898988297294, 0.8272411112352334, 3.8800000000000145],
            ]
        ),
        final=np.array(
            [
                [-0.3412897503897475, -0.06659771688535833, -0.1239845701561207],
                [0.795552975572896, 0.03672534628663388, 0.6238932775545529],
            ]
        ),
    ),
    "baseline_lateral": dict(
        landings=np.array(
            [
                [0.0, -0.07500000000000001, 0.0],
                [0.0, 0.32499999999999996, 0.0],
                [0.0, 0.12215882158925884, 0.0],
                [0.0, 0.4756652228116063, 0.0],
                [0.0, 0.2948679551754698, 0.0],
                [0.0, 0.6282753561501986, 0.0],
                [0.0, 0.45827535615019854, 0.0],
                [0.0, 0.7856967703346465, 0.0],
                [0.0, 0.6156967703346463, 0.0],
                [0.0, 0.9445685711270391, 0.0],
                [0.0, 0.7745685711270389, 0.0],
                [0.0, 1.103300341416189, 0.0],
                [0.0, 0.9333003414161891, 0.0],
                [0.0, 1.2620424559893617, 0.0],
                [0.0, 1.092042455989362, 0.0],
                [0.0, 1.4207828821551338, 0.0],
                [0.0, 1.250782882155134, 0.0],
                [0.0, 1.5795234440177706, 0.0],
                [0.0, 1.4095234440177706, 0.0],
                [0.0, 1.73826399095612, 0.0],
                [0.0, 1.5682639909561202, 0.0],
                [0.0, 1.8970045396631758, 0.0],
                [0.0, 1.7270045396631757, 0.0],
                [0.0, 2.055745088213691, 0.0],
            ]
        ),
        final=np.array(
            [
                [0.0, 0.0, 0.0],
                [2.0049502525500764, -0.028877697390483535, -0.7046895517018422],
            ]
        ),
    ),
    "finite_linear": dict(  # re-recorded term by term when the finite gait learnt to stop (see docstring)
        landings=np.array(
            [
                [0.19999999999999998, -0.07500000000000001, 0.09999999999999999],
                [0.19009382347320475, 0.10323413466509102, 0.18],
                [0.3790518385666609, -0.03822621046765759, 0.26],
                [0.36421646359238774, 0.13732336649121343, 0.33999999999999997],
                [0.5370305855965632, 0.018131465267383327, 0.41999999999999993],
                [0.5100593017434666, 0.20852699047124135, 0.4999999999999999],
                [0.6723547261092749, 0.1034754172473637, 0.5800000000000002],
                [0.6400874014839468, 0.30180720662053606, 0.6600000000000005],
                [0.7956866261478909, 0.20737653979848597, 0.7400000000000008],
                [0.7513473293458357, 0.41498167655364154, 0.8200000000000012],
                [0.9071546078924769, 0.3327764365956246, 0.9000000000000014],
                [0.8205311661454076, 0.49710058242479066, 0.9800000000000019],
            ]
        ),
        final=np.array(
            [
                [0.8280738688507511, 4.973435705616365e-07, -5.766427809287394e-07],
                [0.4328289780593144, -4.80719098551599e-06, 3.8999507377731575e-06],
            ]
        ),
    ),
}


def make(name):
    s = SCENARIOS[name]
    return WalkingPatternGenerator(WpgConfig(solver="daqp", **s["cfg"]), s["form"]), s


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_closed_loop_walk_matches_the_recorded_reference(name):
    wpg, s = make(name)
    log = run_lipm(wpg, 20.0, s["cmd"], ramp(s["push"]) if s["push"] else None)
    assert log.failures == 0 and wpg.relaxations == 0
    landings = np.array([[*fp.position, fp.yaw] for _, fp in log.landings])
    ref = REFERENCE[name]
    assert landings.shape == ref["landings"].shape
    np.testing.assert_allclose(landings, ref["landings"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(log.com[-1], ref["final"], rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", ["pushed", "turning", "finite_linear"])
def test_cached_maps_give_the_qp_of_a_wpg_that_caches_nothing_at_every_tick(name):
    s = SCENARIOS[name]
    cached = WalkingPatternGenerator(WpgConfig(solver="daqp", **s["cfg"]), s["form"])
    fresh = WalkingPatternGenerator(WpgConfig(solver="daqp", **s["cfg"]), s["form"], cache_size=0)
    wrench_at = ramp(s["push"])
    problems = []
    original = fresh.solver.solve
    fresh.solver.solve = lambda problem, warm=None: problems.append(problem) or original(problem, warm)
    # every tick, the relaxed QP too: asked twice, so that the second answer comes from the structure's maps
    # (a turning walk meets each structure once: its maps would never be used), against the terms at P
    reference = WalkingPatternGenerator(cached.config, s["form"], cache_size=0)
    assemble, from_maps = cached._problem, []

    def checked(tick, relax=False):
        answer = assemble(tick, relax)
        # heights that differ from the last plan's (a changing f^z) are used once: nothing is kept under them
        moved = cached.plan is not None and not np.array_equal(tick.zmp_height, cached.plan.zmp_height)
        for relaxed in (relax, not relax):
            assemble(tick, relaxed)
            a, b = assemble(tick, relaxed), reference._problem(tick, relaxed)
            from_maps.append((moved, any(a.C is maps.C for maps in cached._maps._entries.values())))
            for name in ("H", "g", "C", "lower", "upper"):
                u, v = getattr(a, name), getattr(b, name)
                finite = np.isfinite(v)
                np.testing.assert_array_equal(np.isfinite(u), finite, err_msg=name)
                scale = max(1.0, float(np.abs(v[finite]).max(initial=0.0)))
                np.testing.assert_allclose(u[finite], v[finite], rtol=0, atol=1e-12 * scale, err_msg=name)
        return answer

    cached._problem = checked
    log = run_lipm(cached, 6.0, s["cmd"], wrench_at)
    run_lipm(fresh, 6.0, s["cmd"], wrench_at)
    assert log.failures == 0 and len(problems) == 60
    assert len(from_maps) == 120
    assert all(used != moved for moved, used in from_maps)
    moved = sum(moved for moved, _ in from_maps) // 2
    # f^z ramps in from 1 s to 4 s there: 30 ticks, and the first after it (its linear prediction still slopes)
    assert moved == (31 if name == "finite_linear" else 0)
    # (the solver's kept workspace and a fresh solve differ by ~1e-11: the walks are equal to 1e-9, not bitwise)
    np.testing.assert_allclose(cached.plan.jerk, fresh.plan.jerk, rtol=0, atol=1e-9)
    # the last tick's QP, from cached maps on one side, built afresh on the other
    for u, v in zip(
        (cached.last_problem.H, cached.last_problem.C, cached.last_problem.g, cached.last_problem.lower),
        (problems[-1].H, problems[-1].C, problems[-1].g, problems[-1].lower),
        strict=True,
    ):
        np.testing.assert_allclose(u, v, rtol=0, atol=1e-9 * max(1.0, np.abs(v[np.isfinite(v)]).max()))


def test_a_periodic_walk_reuses_its_qp_matrices():
    wpg, s = make("pushed")
    seen = []
    original = wpg.solver.solve
    wpg.solver.solve = lambda problem, warm=None: seen.append((id(problem.H), id(problem.C))) or original(problem, warm)
    run_lipm(wpg, 20.0, s["cmd"], ramp(s["push"]))
    # once the push has ramped in (4 s), each tick of a step (0.8 s = 8 ticks) meets the matrices of the same
    # tick one step earlier: the solver's workspace is kept (see wpg.solver.DaqpBackend)
    assert len(set(seen[40:])) <= 8 < len(seen[40:])


def test_a_new_formulation_or_weight_on_a_running_wpg_takes_effect():
    from wpg.formulations import Weights, make_formulation

    state, push, cmd = np.array([[0.01, 0.05, 0.1], [-0.02, 0.1, -0.3]]), [40.0, 0, 0, 0, -10.0, 0], (0.1, 0, 0)
    running = WalkingPatternGenerator(WpgConfig())
    before = running.build(0.5, state, push, cmd)[0]
    heavier = Weights(zmp=5.0, jerk=1e-4)
    running.set_formulation(make_formulation("standard", heavier))
    after = running.build(0.5, state, push, cmd)[0]
    new = WalkingPatternGenerator(WpgConfig(weights=heavier)).build(0.5, state, push, cmd)[0]
    np.testing.assert_array_equal(after.H, new.H)
    np.testing.assert_array_equal(after.g, new.g)
    assert np.abs(after.H - before.H).max() > 1.0


def test_daqp_workspace_answers_like_a_one_off_solve():
    from wpg.solver import DaqpBackend, QpProblem

    rng = np.random.default_rng(1)
    n, m = 8, 12
    A = rng.normal(size=(n, n))
    H, C = A @ A.T + n * np.eye(n), rng.normal(size=(m, n))
    backend = DaqpBackend()
    warm = None
    for _ in range(5):  # the same H and C objects: the first solve is one-off, then the workspace
        problem = QpProblem(H, rng.normal(size=n), C, -rng.uniform(0.1, 1.0, m), rng.uniform(0.1, 1.0, m))
        x, y, _ = backend.solve(problem, warm)
        x1, y1, _ = DaqpBackend().solve(problem, warm)  # a fresh backend: one-off solve
        np.testing.assert_array_equal(x, x1)
        np.testing.assert_array_equal(y, y1)
        warm = (x, y)
    assert backend._models[(id(H), id(C))][2] is not None
