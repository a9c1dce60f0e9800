"""``troupe-study``: the paper's comparative evaluation in one command, resumable, ending in its report.

    troupe-study run my_study.yaml --out studies/mine        # or --preset NAME; --tasks/--algos/--seeds narrow it
    troupe-study run --preset paper-2020 --out studies/p2020 --backend ray --address auto
    troupe-study run --preset paper-2021 --out x --dry-run   # runs, steps and CPU-hours; nothing runs
    troupe-study status studies/mine
    troupe-study report studies/mine
    troupe-study presets

A refused input (an unknown key, task or algorithm in the study file, a
folder that holds another study, a second driver on a folder) is one line,
``troupe-study: <problem and fix>``, with exit status 2, before anything runs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from troupe_baselines.cli_input import REFUSED, OneLineParser, UsageError, at_least, refuse
from troupe_baselines.study.yaml_lines import StudyError


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="troupe-study", description="Run, follow and report a comparative study.")
    sub = p.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="train every run not yet finished, then select and report")
    run.add_argument("file", nargs="?", type=Path, help="the study file (YAML); or --preset")
    run.add_argument("--preset", help="a shipped study (troupe-study presets lists them)")
    run.add_argument("--out", type=Path, help="the study folder (made if missing; the same folder continues it)")
    run.add_argument("--tasks", nargs="+", metavar="TASK", help="only these of the study's tasks")
    run.add_argument("--algos", nargs="+", metavar="ALGO", help="only these of the study's algorithms (labels)")
    run.add_argument("--seeds", nargs="+", type=at_least(0), metavar="SEED", help="only these of the study's seeds")
    run.add_argument(
        "--seed-groups",
        action="store_true",
        help="train a configuration's seeds together, one process per group (the study file's seed_groups: true)",
    )
    run.add_argument("--backend", choices=["local", "ray"], default="local", help="local process pool or Ray")
    run.add_argument("--address", help="the Ray cluster's address (default: RAY_ADDRESS, else a local Ray)")
    run.add_argument("--workers", type=at_least(1), help="runs at once (default: the cores here; Ray: its CPUs)")
    run.add_argument("--dry-run", action="store_true", help="print the runs, steps and CPU-hours; run nothing")
    run.add_argument("--measure", type=at_least(1), metavar="STEPS", help="with --dry-run: time STEPS-step runs here")
    run.add_argument("--retry-failed", action="store_true", help="try the runs an earlier driver recorded failed")
    run.add_argument("--no-report", action="store_true", help="stop after training (troupe-study report later)")
    for name, text in (("status", "done / running / failed / left, and the ETA"), ("report", "select and report")):
        cmd = sub.add_parser(name, help=text)
        cmd.add_argument("folder", type=Path, help="the study folder")
    sub.add_parser("presets", help="list the shipped studies and named configs")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return COMMANDS[args.command](args)
    except (StudyError, *REFUSED) as err:
        return refuse("troupe-study", err)
    except KeyboardInterrupt:
        print("troupe-study: stopped; the same command continues the study", file=sys.stderr)
        return 130


def _study(args: argparse.Namespace):
    from troupe_baselines.study.api import Study

    if (args.file is None) == (args.preset is None):
        raise UsageError("give a study file or --preset NAME (one of them)")
    narrowing = {"tasks": args.tasks, "algorithms": args.algos, "seeds": args.seeds}
    if getattr(args, "seed_groups", False):
        narrowing["seed_groups"] = True
    return Study.preset(args.preset, **narrowing) if args.preset else Study.from_file(args.file, **narrowing)


def run_command(args: argparse.Namespace) -> int:
    study = _study(args)
    if args.measure and not args.dry_run:
        raise UsageError("--measure goes with --dry-run")
    if args.dry_run:
        from troupe_baselines.study.dry_run import print_dry_run

        print_dry_run(study, args.measure, args.workers)
        return 0
    if args.out is None:
        raise UsageError("give --out FOLDER, the study folder (the same folder continues a study)")
    if args.out.exists() and not args.out.is_dir():
        raise UsageError(f"--out {args.out} is a file; give a folder")
    out = study.run(args.out, args.backend, args.workers, args.address, args.retry_failed, not args.no_report)
    print(f"troupe-study: study folder {args.out}" + (f", report {out}/index.html" if not args.no_report else ""))
    return 0


def status_command(args: argparse.Namespace) -> int:
    from troupe_baselines.study.api import Study

    print(Study.in_folder(args.folder).status(args.folder))
    return 0


def report_command(args: argparse.Namespace) -> int:
    from troupe_baselines.study.api import Study
    from troupe_baselines.study.backends import default_workers

    out = Study.in_folder(args.folder).report(args.folder, default_workers())
    print(f"troupe-study: report in {out}/ (open {out / 'index.html'})")
    return 0


def presets_command(args: argparse.Namespace) -> int:
    from troupe_baselines.study.presets import config_names, preset_names

    print("studies (--preset):", ", ".join(preset_names()))
    print("named configs (use: NAME in a study file, or troupe-train --config NAME):")
    for name in config_names():
        print(f"  {name}")
    return 0


COMMANDS = {"run": run_command, "status": status_command, "report": report_command, "presets": presets_command}

if __name__ == "__main__":
    sys.exit(main())
