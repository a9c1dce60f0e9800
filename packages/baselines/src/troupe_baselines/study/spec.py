"""The study file: its keys, their meaning, and the checks that refuse a bad one before anything runs.

A study file (YAML) or ``Study(**keys)`` takes::

    name: my-study
    tasks: [lbf/8x8-2p-3f-v0, mymodule:make_env]      # troupe_envs ids or module:callable
    algorithms: [iql, {name: qmix-ns, algorithm: qmix, set: {share_parameters: false}}]
    seeds: 3                                          # 0, 1, 2; or a list
    budget: {off_policy: 2000000, on_policy: 20000000, family: {rware: {off_policy: 4000000}}}
    evaluation: {evaluations: 40, episodes: 100}      # 40 evaluations after the one at step 0
    checkpoints: 10                                   # resumable checkpoints per run
    configs:                                          # per algorithm: named configurations
      iql: {default: {}, fast: {set: {learning_rate: 5.0e-4}}}
      qmix: {lbf-2021: {use: paper-2021/qmix-lbf}, search: {grid: {hidden_dim: [64, 128]}}}
      ia2c: {paper: {family: {mpe: {set: {standardise_rewards: batch}}}}}
    search: {tasks: {lbf: lbf/15x15-3p-5f-v0}, seeds: 3}   # optional: pick a config per family first
    reevaluation: {episodes: 1000}                   # the selected step's models, re-evaluated
    models: all                                       # keep every evaluation's model; "selected": prune after
    retries: 1
    seed_groups: false                                # true: a config's seeds train together in one process
    report: {interval: std, paper: paper-2020, bootstrap: 1000}   # std or ci95 (t-tests); paper values beside

A configuration is ``{use: NAME or [NAMES], set: {...}, grid: {key: [values]}, family: {FAMILY: {...}}}``
(later wins: named configs, then ``set``, then the family's, then a grid point);
a plain mapping of hyperparameters is ``set``, a string is ``use``.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from troupe_baselines import ALGORITHMS
from troupe_baselines.study.yaml_lines import Located, LocatedList, StudyError

TOP_KEYS = (
    "name", "tasks", "algorithms", "seeds", "budget", "evaluation", "checkpoints", "configs", "search",
    "reevaluation", "models", "retries", "seed_groups", "report",
)  # fmt: skip
OFF_POLICY = frozenset({"iql", "vdn", "qmix", "maddpg"})  # the paper's off-policy algorithms (10x fewer steps)


@dataclasses.dataclass(frozen=True)
class Algorithm:
    """An algorithm of the study under its label (``qmix``, or ``qmix-ns`` with ``share_parameters: false``)."""

    label: str
    algorithm: str
    fixed: dict[str, Any] = dataclasses.field(default_factory=dict)

    @property
    def off_policy(self) -> bool:
        return self.algorithm in OFF_POLICY


@dataclasses.dataclass(frozen=True)
class StudySpec:
    """A checked study: every value resolved to its default where the file leaves it out."""

    name: str
    tasks: tuple[str, ...]
    algorithms: tuple[Algorithm, ...]
    seeds: tuple[int, ...]
    budget: dict[str, Any]
    evaluations: int = 40
    eval_episodes: int = 100
    checkpoints: int = 10
    configs: dict[str, dict[str, Any]] = dataclasses.field(default_factory=dict)
    search: dict[str, Any] | None = None  # {"tasks": {family: task}, "seeds": (...)}
    reevaluation_episodes: int = 0
    models: str = "all"
    retries: int = 1
    seed_groups: bool = False  # the seeds of a (task, algorithm, config) as one SeedGroup where it stacks
    report: dict[str, Any] = dataclasses.field(
        default_factory=lambda: {"interval": "std", "paper": None, "bootstrap": 1000}
    )

    def algorithm(self, label: str) -> Algorithm:
        return next(a for a in self.algorithms if a.label == label)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> StudySpec:
        """The study that :meth:`to_json` gave."""
        values = dict(data)
        values["tasks"], values["seeds"] = tuple(data["tasks"]), tuple(data["seeds"])
        values["algorithms"] = tuple(Algorithm(**a) for a in data["algorithms"])
        if data["search"] is not None:
            values["search"] = {**data["search"], "seeds": tuple(data["search"]["seeds"])}
        return cls(**values)

    def to_json(self) -> dict[str, Any]:
        """The study as plain JSON values (what ``study.json`` in the study folder holds)."""
        out = dataclasses.asdict(self)
        out["algorithms"] = [dataclasses.asdict(a) for a in self.algorithms]
        return _plain(out)


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def _where(node: Any, key: Any = None) -> str:
    if isinstance(node, (Located, LocatedList)) and (node.line or key is not None):
        line = node.line_of(key) if key is not None else node.line
        return f"line {line}: " if line else ""
    return ""


def _fail(node: Any, key: Any, message: str) -> StudyError:
    return StudyError(f"{_where(node, key)}{message}")


def _mapping(node: Any, key: Any, what: str, allowed: tuple[str, ...] | None = None) -> dict[str, Any]:
    value = node[key] if key is not None else node
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise _fail(node, key, f"{what} must be a mapping (key: value), got {type(value).__name__} {value!r}")
    if allowed is not None:
        unknown = [k for k in value if k not in allowed]
        if unknown:
            raise _fail(value, unknown[0], f"{what} has no key {unknown[0]!r}; its keys are {', '.join(allowed)}")
    return value


def _count(node: Any, key: Any, what: str, minimum: int = 1) -> int:
    value = node[key]
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise _fail(node, key, f"{what} must be an integer >= {minimum}, got {value!r}")
    return value


def _seeds(node: Any, key: str, what: str) -> tuple[int, ...]:
    value = node[key]
    if isinstance(value, int) and not isinstance(value, bool):
        if value < 1:
            raise _fail(node, key, f"{what} must be a count >= 1 or a list of seeds, got {value!r}")
        return tuple(range(value))
    if not isinstance(value, list) or not value:
        raise _fail(node, key, f"{what} must be a count or a non-empty list of integers, got {value!r}")
    for i, seed in enumerate(value):
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise _fail(value, i, f"{what}: {seed!r} is not a seed (an integer >= 0)")
    if len(set(value)) < len(value):
        raise _fail(node, key, f"{what} lists a seed twice: {value}")
    return tuple(value)


def _tasks(node: Any) -> tuple[str, ...]:
    from troupe_baselines.cli_input import UsageError, make_env_factory

    tasks = node.get("tasks")
    if not isinstance(tasks, list) or not tasks:
        raise _fail(node, "tasks", "tasks must be a non-empty list of troupe_envs ids or module:callable")
    for i, task in enumerate(tasks):
        if not isinstance(task, str):
            raise _fail(tasks, i, f"task {task!r} is not a string; give a troupe_envs id or module:callable")
        try:
            make_env_factory(task)
        except UsageError as err:
            raise _fail(tasks, i, f"task {task!r}: {err}") from None
    if len(set(tasks)) < len(tasks):
        raise _fail(node, "tasks", "tasks lists a task twice")
    return tuple(tasks)


def _algorithms(node: Any) -> tuple[Algorithm, ...]:
    entries = node.get("algorithms")
    if not isinstance(entries, list) or not entries:
        raise _fail(
            node, "algorithms", f"algorithms must be a non-empty list; the algorithms are {', '.join(ALGORITHMS)}"
        )
    out = []
    for i, entry in enumerate(entries):
        if isinstance(entry, str):
            entry = {"name": entry, "algorithm": entry}
        elif isinstance(entry, dict):
            _mapping(entries, i, "an algorithm entry", ("name", "algorithm", "set"))
        else:
            raise _fail(entries, i, f"algorithm {entry!r}: give a name or {{name, algorithm, set}}")
        algo = entry.get("algorithm", entry.get("name"))
        if algo not in ALGORITHMS:
            raise _fail(entries, i, f"unknown algorithm {algo!r}; the algorithms are {', '.join(ALGORITHMS)}")
        label = str(entry.get("name", algo))
        fixed = dict(_mapping(entry, "set", f"algorithm {label}'s set")) if "set" in entry else {}
        if label in [a.label for a in out]:
            raise _fail(entries, i, f"algorithm {label!r} is listed twice; give the second a name of its own")
        out.append(Algorithm(label, algo, fixed))
    return tuple(out)


def _budget(node: Any) -> dict[str, Any]:
    if "budget" not in node:
        raise _fail(node, None, "the study has no budget; give budget: {off_policy: STEPS, on_policy: STEPS}")
    budget = _mapping(node, "budget", "budget", ("off_policy", "on_policy", "family"))
    out: dict[str, Any] = {}
    for kind in ("off_policy", "on_policy"):
        if kind not in budget:
            raise _fail(budget, None, f"budget has no {kind}; give both off_policy and on_policy (steps)")
        out[kind] = _count(budget, kind, f"budget.{kind}")
    out["family"] = {}
    per_family = _mapping(budget, "family", "budget.family") if "family" in budget else {}
    for family in per_family:
        given = _mapping(per_family, family, f"budget.family.{family}", ("off_policy", "on_policy"))
        out["family"][family] = {k: _count(given, k, f"budget.family.{family}.{k}") for k in given}
    return out


def parse_study(data: Any, source: str = "the study") -> StudySpec:
    """The checked :class:`StudySpec` of a loaded study file or ``Study(**keys)``; a :class:`StudyError` if refused."""
    try:
        return _parse(data)
    except StudyError as err:
        raise StudyError(f"{source}: {err}") from None


def _parse(data: Any) -> StudySpec:
    from troupe_baselines.study.configs import check_configs

    node = _mapping(data, None, "a study file", TOP_KEYS)
    tasks = _tasks(node)
    algorithms = _algorithms(node)
    if "seeds" not in node:
        raise _fail(node, None, "the study has no seeds; give seeds: COUNT or a list")
    families = {family_of(t) for t in tasks}
    evaluation = _mapping(node, "evaluation", "evaluation", ("evaluations", "episodes")) if "evaluation" in node else {}
    search = _search(node) if "search" in node else None
    reevaluation = _mapping(node, "reevaluation", "reevaluation", ("episodes",)) if "reevaluation" in node else {}
    report = _mapping(node, "report", "report", ("interval", "paper", "bootstrap")) if "report" in node else {}
    if report.get("interval", "std") not in ("std", "ci95"):
        raise _fail(report, "interval", f"report.interval must be std or ci95, got {report['interval']!r}")
    if report.get("paper") not in (None, "paper-2020"):
        raise _fail(report, "paper", f"report.paper must be paper-2020 (Table 3) or left out, got {report['paper']!r}")
    seed_groups = node.get("seed_groups", False)
    if not isinstance(seed_groups, bool):
        raise _fail(node, "seed_groups", f"seed_groups must be true or false, got {seed_groups!r}")
    models = node.get("models", "all")
    if models not in ("all", "selected"):
        raise _fail(node, "models", f"models must be all (keep every evaluation's model) or selected, got {models!r}")
    spec = StudySpec(
        name=str(node.get("name", "study")),
        tasks=tasks,
        algorithms=algorithms,
        seeds=_seeds(node, "seeds", "seeds"),
        budget=_budget(node),
        evaluations=_count(evaluation, "evaluations", "evaluation.evaluations") if "evaluations" in evaluation else 40,
        eval_episodes=_count(evaluation, "episodes", "evaluation.episodes") if "episodes" in evaluation else 100,
        checkpoints=_count(node, "checkpoints", "checkpoints") if "checkpoints" in node else 10,
        configs={},
        search=search,
        reevaluation_episodes=_count(reevaluation, "episodes", "reevaluation.episodes", 0) if reevaluation else 0,
        models=models,
        retries=_count(node, "retries", "retries", 0) if "retries" in node else 1,
        seed_groups=seed_groups,
        report={
            "interval": report.get("interval", "std"),
            "paper": report.get("paper"),
            "bootstrap": _count(report, "bootstrap", "report.bootstrap") if "bootstrap" in report else 1000,
        },
    )
    configs = check_configs(node, spec, families | set((search or {}).get("tasks", {})))
    return dataclasses.replace(spec, configs=configs)


def _search(node: Any) -> dict[str, Any]:
    from troupe_baselines.cli_input import UsageError, make_env_factory

    search = _mapping(node, "search", "search", ("tasks", "seeds"))
    tasks = _mapping(search, "tasks", "search.tasks") if "tasks" in search else {}
    if not tasks:
        raise _fail(search, None, "search needs tasks: {FAMILY: TASK}, the task each family's configs are tuned on")
    for family, task in tasks.items():
        if not isinstance(task, str) or family_of(task) != family:
            raise _fail(tasks, family, f"search.tasks.{family} must be a task of family {family}, got {task!r}")
        try:
            make_env_factory(task)
        except UsageError as err:
            raise _fail(tasks, family, f"search task {task!r}: {err}") from None
    seeds = _seeds(search, "seeds", "search.seeds") if "seeds" in search else (0, 1, 2)
    return {"tasks": dict(tasks), "seeds": seeds}


def family_of(task: str) -> str:
    """The environment family of a task: ``lbf/8x8-2p-3f-v0`` -> ``lbf``; ``module:callable`` -> ``module``."""
    if ":" in task and "/" not in task.split(":", 1)[0]:
        return task.split(":", 1)[0].rsplit(".", 1)[-1]
    return task.split("/", 1)[0]


def narrow(
    spec: StudySpec,
    tasks: list[str] | None = None,
    algorithms: list[str] | None = None,
    seeds: list[int] | None = None,
    seed_groups: bool = False,
) -> StudySpec:
    """``spec`` with only the given tasks, algorithm labels and seeds (``--tasks/--algos/--seeds``), and seed groups
    on with ``seed_groups`` (``--seed-groups``)."""
    for given, have, what in (
        (tasks, spec.tasks, "task"),
        (algorithms, [a.label for a in spec.algorithms], "algorithm"),
    ):
        unknown = [g for g in given or [] if g not in have]
        if unknown:
            raise StudyError(f"the study has no {what} {unknown[0]!r}; its {what}s are {', '.join(have)}")
    unknown_seeds = [s for s in seeds or [] if s not in spec.seeds]
    if unknown_seeds:
        raise StudyError(f"the study has no seed {unknown_seeds[0]}; its seeds are {list(spec.seeds)}")
    return dataclasses.replace(
        spec,
        tasks=tuple(t for t in spec.tasks if tasks is None or t in tasks),
        algorithms=tuple(a for a in spec.algorithms if algorithms is None or a.label in algorithms),
        seeds=tuple(s for s in spec.seeds if seeds is None or s in seeds),
        configs={k: v for k, v in spec.configs.items() if algorithms is None or k in algorithms},
        seed_groups=spec.seed_groups or seed_groups,
    )
