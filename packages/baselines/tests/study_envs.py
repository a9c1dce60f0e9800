"""Envs for the study tests, named as ``study_envs:NAME`` tasks (the tests put this folder on PYTHONPATH)."""

import troupe_envs


def broken():
    """LBF 8x8-2p-3f whose training env raises after 100 steps (before any checkpoint): a run that always fails."""
    env = troupe_envs.make("lbf/8x8-2p-3f-v0")
    real, count = env.step, [0]

    def step(actions):
        count[0] += 1
        if count[0] > 100:
            raise RuntimeError("the env broke (a test)")
        return real(actions)

    env.step = step
    return env


def nan_rewards():
    """LBF 8x8-2p-3f whose rewards are NaN: the run's parameters become NaN, a diverged run."""
    env = troupe_envs.make("lbf/8x8-2p-3f-v0")
    real = env.step

    def step(actions):
        obs, rewards, terms, truncs, infos = real(actions)
        return obs, {a: float("nan") for a in rewards}, terms, truncs, infos

    env.step = step
    return env
