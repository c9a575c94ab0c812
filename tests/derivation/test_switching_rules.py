"""The generated switching rules: the one-run form the kernels call is the vectorized form."""

import inspect

import numpy as np
import pytest

from derivation import extended_car_phases as car_rules
from derivation import extended_phases as rules
from homovis.generated import extended_car_phases, extended_phases

# The measured arguments' spreads, around the thresholds the rules compare them with (drawn
# with NaN sometimes); every other argument but the phase and ``tries`` is a threshold.
SCALES = {
    "h13": 40.0,
    "phi_t": 0.6,
    "phi": 0.6,
    "z_hat": 6.0,
    "x_hat": 1.0,
}


def _draws(rng: np.random.Generator, module, count: int) -> dict[str, np.ndarray]:
    names = list(inspect.signature(module.next_phase_one_run).parameters)
    highest = max(v for k, v in vars(module).items() if k.isupper() and isinstance(v, int))
    drawn = {"phase": rng.integers(0, highest + 1, count)}
    for name in names[1:]:
        if name == "tries":
            drawn[name] = rng.integers(-1, 3, count)
            continue
        scale = SCALES.get(name, 1.0)
        value = rng.normal(0.0, scale, count)
        if name in SCALES:  # a measurement: sometimes not finite
            value[rng.random(count) < 0.02] = np.nan
        else:  # a threshold: positive
            value = np.abs(value)
        drawn[name] = value
    return drawn


@pytest.mark.parametrize(
    ("module", "switching"),
    [(extended_phases, rules.SWITCHING), (extended_car_phases, car_rules.SWITCHING)],
)
def test_the_one_run_switching_rules_give_the_vectorized_rules_phase(module, switching):
    drawn = _draws(np.random.default_rng(4), module, 20_000)
    vectorized = module.next_phase(*drawn.values())
    one_by_one = [
        module.next_phase_one_run(*(value[k] for value in drawn.values()))
        for k in range(len(vectorized))
    ]
    np.testing.assert_array_equal(one_by_one, vectorized)
    # Every rule's switch is among the draws, or the comparison proves little.
    switches = set(zip(drawn["phase"].tolist(), vectorized.tolist(), strict=True))
    assert {(rule.source, rule.target) for rule in switching.rules} <= switches
