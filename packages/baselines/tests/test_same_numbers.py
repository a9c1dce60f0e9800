"""Same seed, same numbers: every algorithm trains to the parameters it trained to before the restructuring."""

import json

import pytest
from same_numbers import CASES, FIXTURE, machine, train


@pytest.mark.parametrize("name", sorted(CASES))
def test_training_gives_the_recorded_parameters(name):
    recorded = json.loads(FIXTURE.read_text())  # {machine: {case: digests}}
    digests = train(name)
    assert any(cases[name] == digests for cases in recorded.values()), (
        f"{name} on {machine()}: no recorded machine's digests (recorded: {sorted(recorded)})"
    )
