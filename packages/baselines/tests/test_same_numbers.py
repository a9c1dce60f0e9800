"""Same seed, same numbers: every algorithm trains to the parameters it trained to before the restructuring."""

import json

import pytest
from same_numbers import CASES, FIXTURE, train


@pytest.mark.parametrize("name", sorted(CASES))
def test_training_gives_the_recorded_parameters(name):
    recorded = json.loads(FIXTURE.read_text())[name]
    assert train(name) == recorded
