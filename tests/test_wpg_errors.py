"""Each bad input of the wpg package gives its own clear error."""

import math

import numpy as np
import pytest

from wpg.errors import ConfigError, ModelError, WpgError
from wpg.formulations import Weights, make_formulation
from wpg.gait import FootGeometry, GaitTiming
from wpg.model import LipmModel
from wpg.mpc import WalkingPatternGenerator, WpgConfig
from wpg.prediction import make_predictor
from wpg.preview import Preview
from wpg.solver import QpSolver

STAND = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])


def test_vertical_force_at_or_above_weight_is_refused():
    model = LipmModel(39.0, 0.72, 9.81)
    msg = (
        "external vertical force f^z = 382.59 N must stay below m g = 382.59 N (mass 39 kg): "
        "the feet would leave the ground"
    )
    with pytest.raises(ModelError) as err:
        model.zmp(STAND, [0, 0, 39.0 * 9.81, 0, 0, 0])
    assert str(err.value) == msg
    with pytest.raises(ModelError, match="must stay below m g"):
        WalkingPatternGenerator(WpgConfig(solver="daqp")).tick(0.0, STAND, [0, 0, 500.0, 0, 0, 0])


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(mass=0.0), "mass must be > 0, got 0.0"),
        (dict(mass=-3.0), "mass must be > 0, got -3.0"),
        (dict(com_height=0.0), "com_height must be > 0, got 0.0"),
        (dict(gravity=math.nan), "gravity must be finite, got nan"),
    ],
)
def test_non_positive_or_nan_model_parameters(kwargs, message):
    with pytest.raises(ModelError) as err:
        LipmModel(**kwargs)
    assert str(err.value) == message


def test_non_positive_period_and_bad_horizon():
    with pytest.raises(ModelError, match=r"^period must be > 0, got -0.1$"):
        Preview(-0.1, 16)
    with pytest.raises(ModelError, match=r"^horizon must be a positive integer, got 2.5$"):
        Preview(0.1, 2.5)
    with pytest.raises(ConfigError, match=r"^horizon must be an integer >= 2, got 1$"):
        WpgConfig(horizon=1)


def test_nan_inputs_to_a_tick():
    wpg = WalkingPatternGenerator(WpgConfig(solver="daqp"))
    bad_state = STAND.copy()
    bad_state[0, 1] = np.nan
    with pytest.raises(ModelError, match=r"^CoM state must be finite"):
        wpg.tick(0.0, bad_state)
    with pytest.raises(ModelError, match=r"^wrench must be finite"):
        wpg.tick(0.0, STAND, [np.inf, 0, 0, 0, 0, 0])
    with pytest.raises(ModelError, match=r"^command must be finite"):
        wpg.tick(0.0, STAND, None, (np.nan, 0.0, 0.0))
    with pytest.raises(ModelError, match=r"^CoM state must have shape \(2, 3\)"):
        wpg.tick(0.0, np.zeros(6))


def test_unknown_names_list_the_valid_ones():
    with pytest.raises(ConfigError) as err:
        make_formulation("dancer")
    assert str(err.value) == "unknown formulation 'dancer'; valid: ['standard', 'baseline', 'follower', 'leader']"
    with pytest.raises(ConfigError) as err:
        QpSolver("cplex")
    assert str(err.value) == "unknown QP solver 'cplex'; valid: ['daqp', 'proxsuite']"
    with pytest.raises(ConfigError) as err:
        make_predictor("oracle")
    assert str(err.value) == "unknown wrench prediction 'oracle'; valid: ['constant', 'linear', 'none', 'partner']"
    with pytest.raises(ConfigError) as err:
        GaitTiming(first_swing="middle")
    assert str(err.value) == "first_swing must be one of ['left', 'right'], got 'middle'"


def test_gait_durations_must_be_multiples_of_the_period():
    with pytest.raises(ConfigError) as err:
        WpgConfig(gait=GaitTiming(single_support=0.75))
    assert str(err.value) == "gait.single_support = 0.75 s must be a whole multiple of the WPG period 0.1 s"


def test_bad_geometry_and_weights():
    with pytest.raises(ConfigError, match="feet margins must be smaller than the sole half-size"):
        FootGeometry(margin_x=0.2)
    with pytest.raises(ConfigError, match=r"feet.lateral_min must be in \(0, lateral_max = 0.4\), got 0.5"):
        FootGeometry(lateral_min=0.5)
    with pytest.raises(ConfigError, match="weights.jerk must be > 0"):
        Weights(jerk=0.0)
    with pytest.raises(ConfigError, match=r"weights.zmp must be a finite value >= 0, got -1"):
        Weights(zmp=-1.0)


def test_one_root_error_type():
    for cls in (ModelError, ConfigError):
        assert issubclass(cls, WpgError) and issubclass(cls, ValueError)
