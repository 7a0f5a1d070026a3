"""A measured f^z that changes every tick changes the ZMP heights (eq. 6): the WPG rebuilds the ZMP's pieces
and keeps the rest under the structure without them. Its QPs against those of a WPG that caches nothing."""

import copy
from dataclasses import dataclass

import numpy as np
import pytest

from wpg.cache import BoundedCache
from wpg.errors import ConfigError
from wpg.formulations import Formulation, Weights, make_formulation
from wpg.lipm_plant import LipmPlant
from wpg.mpc import WalkingPatternGenerator, WpgConfig
from wpg.solver import QpSolver
from wpg.terms import Term, WrenchBox
from wpg.trajectory import ComTrajectory


def uncached(wpg: WalkingPatternGenerator) -> WalkingPatternGenerator:
    """A copy of ``wpg`` in its current state that caches nothing: every tick built afresh from the terms."""
    fresh = copy.deepcopy(wpg, {id(wpg.solver): QpSolver(wpg.config.solver)})
    for name, value in vars(fresh).items():
        if isinstance(value, BoundedCache):
            setattr(fresh, name, BoundedCache(0))
    return fresh


def leader(viability: bool = False, prediction: str = "constant") -> WalkingPatternGenerator:
    trajectory = ComTrajectory([[0.0, 0.0], [1.0, 0.0]], 10.0, start_time=1.0)
    form = make_formulation(
        "leader", Weights(jerk=10.0, wrench=1e-4), trajectory=trajectory, wrench_bounds=WrenchBox(20.0, 20.0)
    )
    return WalkingPatternGenerator(WpgConfig(viability=viability, prediction=prediction), form)


def assert_same_qp(a, b):
    for name in ("H", "g", "C", "lower", "upper"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape, name
        finite = np.isfinite(y)
        np.testing.assert_array_equal(np.isfinite(x), finite, err_msg=name)
        scale = max(1.0, float(np.max(np.abs(y[finite]), initial=0.0)))
        np.testing.assert_allclose(x[finite], y[finite], rtol=0, atol=1e-12 * scale, err_msg=name)


@pytest.mark.parametrize(
    "viability, prediction",
    [(False, "constant"), (True, "constant"), (False, "linear")],
    ids=["paper", "viability", "linear"],
)
def test_a_new_fz_every_tick_gives_the_qp_of_a_wpg_that_caches_nothing_and_keeps_the_rest(viability, prediction):
    """(With the linear prediction the heights differ from sample to sample too: each row at its own.)"""
    wpg = leader(viability, prediction)
    plant = LipmPlant(wpg.config.model, np.zeros((2, 3)))
    rng = np.random.default_rng(3)
    for i in range(60):
        t = i * wpg.config.period
        wrench = np.zeros(6) if wpg.plan is None else wpg.plan.sample_wrench(t)[0].copy()
        # the hands' measured vertical force [N]; its change extrapolated over 1.6 s stays below m g
        wrench[2] = rng.uniform(-30.0, 30.0) if prediction == "constant" else -10.0 + 5.0 * np.sin(t) + rng.normal()
        fresh = uncached(wpg)
        plan = wpg.tick(t, plant.state, wrench)
        fresh.tick(t, plant.state, wrench)
        assert_same_qp(wpg.last_problem, fresh.last_problem)
        np.testing.assert_allclose(plan.solution.x, fresh.plan.solution.x, rtol=0, atol=1e-9)
        plant.advance(plan.jerk[0], wpg.config.period)
    assert wpg._maps.hits == 0 and wpg._kinematics.hits == 0  # every tick's ZMP heights are new
    # and nothing is kept under them: what is kept is the first tick's (no plan before it to differ from)
    assert len(wpg._kinematics) == len(wpg._costs) == len(wpg._seen) == 1
    # what does not read the ZMP is kept: the structures of a straight walk come back every step
    for cache in (wpg._motion, wpg._term_costs, wpg._kept_without_zmp):
        assert cache.hits > 0.5 * (cache.hits + cache.misses), (cache.hits, cache.misses)


def test_a_constant_fz_keeps_using_the_whole_maps():
    wpg = leader()
    plant = LipmPlant(wpg.config.model, np.zeros((2, 3)))
    for i in range(60):
        t = i * wpg.config.period
        wrench = np.zeros(6) if wpg.plan is None else wpg.plan.sample_wrench(t)[0].copy()
        wrench[2] = -15.0
        plant.advance(wpg.tick(t, plant.state, wrench).jerk[0], wpg.config.period)
    assert wpg._maps.hits > 30 and wpg._costs.hits > 30


@dataclass(frozen=True)
class UndeclaredZmp(Term):
    """Reads the ZMP but does not say so."""

    def residual(self, data, p):
        zmp = data.zmp_from_centre
        return zmp.J, -zmp.at(p)


def test_a_term_reading_the_zmp_without_declaring_it_is_refused():
    base = make_formulation("standard", Weights())
    form = Formulation("undeclared", (*base.objectives, UndeclaredZmp(1.0)), base.constraints)
    wpg = WalkingPatternGenerator(WpgConfig(), form)
    with pytest.raises(ConfigError) as error:
        wpg.tick(0.0, np.zeros((2, 3)))
    assert str(error.value) == "a term read the ZMP without declaring it: set reads_zmp = True on its class"
