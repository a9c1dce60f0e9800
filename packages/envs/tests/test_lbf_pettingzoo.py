"""PettingZoo's own API, seed, render, max-cycles and state tests on every LBF task."""

import warnings

import pytest
from pettingzoo.test import (
    api_test,
    max_cycles_test,
    parallel_api_test,
    parallel_seed_test,
    render_test,
    state_test,
)

import troupe_envs
from troupe_envs import lbf_v0

LBF_TASKS = troupe_envs.tasks("lbf")


@pytest.mark.parametrize("task_id", LBF_TASKS)
def test_parallel_api(task_id):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # PettingZoo reports contract problems as warnings
        parallel_api_test(troupe_envs.make(task_id), num_cycles=200)


@pytest.mark.parametrize("task_id", LBF_TASKS)
def test_parallel_seed(task_id):
    parallel_seed_test(lambda: troupe_envs.make(task_id), num_cycles=200)


@pytest.mark.parametrize("task_id", LBF_TASKS)
def test_aec_api(task_id):
    api_test(troupe_envs.make_aec(task_id), num_cycles=200)


@pytest.mark.parametrize("task_id", LBF_TASKS)
def test_render(task_id):
    render_test(lambda render_mode=None: troupe_envs.make_aec(task_id, render_mode=render_mode))


@pytest.mark.parametrize("task_id", LBF_TASKS)
def test_state(task_id):
    state_test(troupe_envs.make_aec(task_id), troupe_envs.make(task_id))


def test_max_cycles():
    max_cycles_test(lbf_v0)


def test_grid_observation_passes_api():
    parallel_api_test(troupe_envs.make("lbf/2s-8x8-2p-3f-v0", grid_observation=True), num_cycles=200)
