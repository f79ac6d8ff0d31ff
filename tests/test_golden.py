"""Same seed, same result: the golden set of ``golden.py`` (the README's main command, the paper's
maps, ten Moving AI rows, the grid and exact planners, a robot radius, the four shipped scenarios)
answered bit for bit as the code answered when it was recorded.

The golden file is the code's own earlier output, not an independent truth: this test guards a
change of layout against changing behaviour. Where a change is meant to alter results, the note of
that change says so and ``python tests/golden.py`` records the set again.
"""

import json
import math

import pytest
from golden import GOLDEN, cases

pytestmark = [pytest.mark.slow, pytest.mark.usefixtures("taichi_cpu")]

EXPECTED = json.loads(GOLDEN.read_text())
CASES = dict(cases())


def same(a, b) -> bool:
    """Equal to the bit, nan equal to nan, through lists and dicts."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


def test_the_golden_set_names_every_case():
    assert sorted(EXPECTED) == sorted(CASES)
    assert len(CASES) == 26


@pytest.mark.parametrize("key", sorted(CASES))
def test_the_same_seed_gives_the_recorded_result(key):
    got = json.loads(json.dumps(CASES[key]()))   # through JSON, as it was stored
    want = EXPECTED[key]
    differing = sorted(k for k in want if not same(got.get(k), want[k]))
    assert same(got, want), f"{key}: differs in {differing}"
