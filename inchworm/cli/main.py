"""``inchworm plan|compile|validate|stats|actions|view``: see docs/cli.md for the exit codes."""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import threading
import time
from pathlib import Path

from inchworm import limits
from inchworm.authoring.command import plan_count
from inchworm.cli.options import (
    UsageError,
    limit_setting,
    load_task,
    megabytes,
    output_dir,
    seconds,
)
from inchworm.cli.schedule import cmd_schedule, key_value_lines
from inchworm.cli.views import cmd_action_view, cmd_reach, cmd_view
from inchworm.compiler.variants import VARIANTS, lifted_actions
from inchworm.dsl.packs import DEFAULT_PACKS, load_actions
from inchworm.errors import (
    ExitCode,
    InchwormError,
    InputError,
    PlanRejected,
    Position,
    Terminated,
    one_line,
)
from inchworm.files import remove_stale_scratch, write_atomic
from inchworm.planner import DEFAULT_PLANNER, PLANNERS, SEARCHES


def cmd_plan(args: argparse.Namespace) -> int:
    from inchworm.planner.base import PlanOptions

    started = time.monotonic()  # the wall-clock time limit bounds the whole command, loading included
    task = load_task(args)
    outdir = Path(args.output)
    for stale in ("plan.txt", "schedule.json", "output.sas"):  # never leave old outputs looking like this run's
        (outdir / stale).unlink(missing_ok=True)
    written = list(task.write_pddl(outdir))
    options = PlanOptions(planner=args.planner, search=args.search, via=args.via, time_limit=args.time_limit,
                          memory_limit=args.memory_limit, workdir=outdir, fd_alias=args.fd_alias,
                          fd_search=args.fd_search, started=started, statics=args.statics,
                          progress=sys.stderr.isatty() and not args.quiet)
    result = task.plan(options=options)
    plan_file = write_atomic(outdir / "plan.txt", result.text())
    print(f"plan: {result.length} steps, found by {result.detail}, accepted by the simulator"
          + (", within capacity at every step" if args.statics else ""))
    written += [outdir / "output.sas"] if (outdir / "output.sas").exists() else []  # Fast Downward read our FDR
    written += [plan_file]
    if args.schedule:
        from inchworm.cli.schedule import write_plan_schedule

        written.append(write_plan_schedule(task, result.steps, outdir))
    print("wrote " + ", ".join(map(str, written)))
    return ExitCode.OK


def cmd_compile(args: argparse.Namespace) -> int:
    from inchworm.progress import Progress

    task = load_task(args)
    outdir = Path(args.output)
    progress = Progress(sys.stderr.isatty() and not args.quiet)
    try:
        progress.show(f"writing {args.format.upper()}")
        if args.format == "fdr":
            written = f"wrote {task.write_fdr(outdir / 'output.sas')}"
        else:
            domain, problem = task.write_pddl(outdir)
            written = f"wrote {domain} and {problem}"
    finally:
        progress.done()
    print(written)
    return ExitCode.OK


def cmd_validate(args: argparse.Namespace) -> int:
    from inchworm.simulator.schedule_file import is_schedule_file

    task = load_task(args)
    result = None  # a schedule's every interleaving is checked; its steps in time order are replayed for statics
    if is_schedule_file(args.plan):
        from inchworm.cli.schedule import validate_schedule_file

        validate_schedule_file(task, args.plan)
    else:
        steps = task.steps(Path(args.plan))
        result = task.validate(steps)
        if not result.ok:
            raise PlanRejected(result, [s.label for s in steps], str(args.plan))
        print(f"{args.plan}: valid, {len(steps)} steps reach the goal")
    if args.statics:
        from inchworm.cli.statics import checked_statics, statics_line

        print(statics_line(checked_statics(task, args.plan, result)))
    return ExitCode.OK


def cmd_stats(args: argparse.Namespace) -> int:
    from inchworm.compiler.stats import task_stats

    task = load_task(args)
    stats = task_stats(task.problem, task.actions, task.variant, translator=args.translator)
    if args.plan is not None:
        from inchworm.cli.statics import statics_figures

        stats.update(statics_figures(task, args.plan))
    print(json.dumps(stats, indent=2) if args.json else "\n".join(key_value_lines(stats)))
    return ExitCode.OK


def cmd_packs(args: argparse.Namespace) -> int:
    from inchworm.dsl.packs import available_packs

    packs = available_packs(tuple(args.actions))
    name_width = max(len(p.name) for p in packs)
    origin_width = max(len(p.origin) for p in packs)
    for pack in packs:
        print(f"{pack.name:<{name_width}}  {pack.origin:<{origin_width}}  {len(pack.actions):>3} actions  {pack.path}")
    return ExitCode.OK


def cmd_actions(args: argparse.Namespace) -> int:
    if args.packs:
        return cmd_packs(args)
    specs = load_actions(tuple(args.actions))
    canonical = lifted_actions(specs, VARIANTS["caco"])
    for spec in specs:
        count = sum(1 for a in canonical if a.schema.spec == spec.name)
        kind = "structure" if spec.becomes_structure else "transit"
        print(f"{spec.name:<24} {count:>3} lifted  -> {kind:<9}  {spec.description.strip()}")
    print(f"{len(canonical)} lifted operators in the canonical (caco) domain")
    return ExitCode.OK


def cmd_draw(args: argparse.Namespace) -> int:
    from inchworm.dsl.drawing import draw_all

    specs = load_actions(tuple(args.actions))
    if args.names:
        known = {s.name for s in specs}
        unknown = [n for n in args.names if n not in known]
        if unknown:
            raise InputError(Position(unknown[0], 1, 1), "no such action in the packs given")
        specs = tuple(s for s in specs if s.name in args.names)
    print(draw_all(specs))
    return ExitCode.OK


def cmd_check(args: argparse.Namespace) -> int:
    from inchworm.authoring.command import check_command

    return check_command(args.packs, args.problem)


def cmd_test(args: argparse.Namespace) -> int:
    from inchworm.authoring.command import test_command

    return test_command(args.packs, args.problem, args.plans, args.seed, args.full_validator)


def cmd_sweep(args: argparse.Namespace) -> int:
    from inchworm.sweep.command import cmd_sweep as sweep

    return sweep(args)


def _add_common(parser: argparse.ArgumentParser, variant: bool = True, actions: bool = True) -> None:
    parser.add_argument("problem", metavar="PROBLEM.yaml")
    if actions:
        parser.add_argument("--actions", nargs="+", default=list(DEFAULT_PACKS), metavar="PACK",
                            help="built-in pack names or directories of YAML specs (default: paper)")
    if variant:
        parser.add_argument("--variant", choices=sorted(VARIANTS), default="caco")
    _add_limit(parser)


def _add_limit(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--limit", type=limit_setting, action="append", default=[], metavar="NAME=VALUE",
                        help="raise or lower one of the input limits (docs/cli.md), e.g. grid_cells=8000000")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):
        raise UsageError(f"{self.prog}: error: {message} (see {self.prog} --help)")


def _add_plan(commands) -> None:
    """The ``plan`` command."""
    plan = commands.add_parser("plan", help="compile, plan (the assembly planner, Fast Downward, or both), "
                                            "check the plan in the simulator")
    _add_common(plan)
    plan.add_argument("--planner", choices=sorted(PLANNERS), default=DEFAULT_PLANNER,
                      help="fd: Fast Downward on the full task; assembly: build order and robot paths; "
                           "auto: both at once, the shorter plan")
    plan.add_argument("--via", choices=("pddl", "fdr"), default="fdr",
                      help="what Fast Downward reads: our direct FDR (default) or the PDDL, through its translator")
    plan.add_argument("--search", choices=tuple(SEARCHES), default="lama",
                      help="a Fast Downward configuration (see docs/cli.md); default lama")
    given = plan.add_mutually_exclusive_group()
    given.add_argument("--fd-alias", default=None, metavar="NAME",
                       help="any Fast Downward alias, passed as it is (instead of --search)")
    given.add_argument("--fd-search", default=None, metavar="STRING",
                       help="any Fast Downward search string, passed as it is (instead of --search)")
    plan.add_argument("--time-limit", type=seconds, default=None, metavar="S",
                      help="wall-clock seconds for the whole command (exit 3 when reached)")
    plan.add_argument("-q", "--quiet", action="store_true", help="no progress line on a terminal")
    plan.add_argument("--memory-limit", type=megabytes, default=None, metavar="MB")
    plan.add_argument("-o", "--output", type=output_dir, default="inchworm-out", metavar="OUTDIR")
    plan.add_argument("--schedule", action="store_true",
                      help="also write OUTDIR/schedule.json: the plan in parallel time steps (docs/schedules.md)")
    plan.add_argument("--statics", action="store_true",
                      help="every step within the connectors' capacities (docs/assembly.md, Statics); exit 1 if none")
    plan.set_defaults(run=cmd_plan)


def _add_task_commands(commands) -> None:
    """``compile``, ``validate``, ``schedule`` and ``stats``: one problem and its plans, no search."""
    compile_ = commands.add_parser("compile", help="write PDDL or FDR for a variant")
    _add_common(compile_)
    compile_.add_argument("--format", choices=("pddl", "fdr"), default="pddl")
    compile_.add_argument("-q", "--quiet", action="store_true", help="no progress line on a terminal")
    compile_.add_argument("-o", "--output", type=output_dir, default="inchworm-out", metavar="OUTDIR")
    compile_.set_defaults(run=cmd_compile)

    validate = commands.add_parser("validate", help="replay a plan (or check a schedule) in the simulator")
    _add_common(validate)
    validate.add_argument("plan", metavar="PLAN|SCHEDULE.json")
    validate.add_argument("--statics", action="store_true",
                          help="also analyse the frame after every step against the connectors' capacities "
                               "(exit 4 at the first overload)")
    validate.set_defaults(run=cmd_validate)

    schedule = commands.add_parser("schedule", help="group a plan's steps into parallel time steps")
    _add_common(schedule)
    schedule.add_argument("plan", metavar="PLAN")
    schedule.add_argument("-o", "--output", default=None, metavar="FILE",
                          help="default schedule.json (schedule.csv with --csv); '-' for stdout")
    schedule.add_argument("--csv", action="store_true", help="write one CSV row per step instead of JSON")
    schedule.set_defaults(run=cmd_schedule)

    stats = commands.add_parser("stats", help="sizes of the compiled task")
    _add_common(stats)
    stats.add_argument("--json", action="store_true")
    stats.add_argument("--translator", action="store_true",
                       help="also run Fast Downward's translator and report its counts")
    stats.add_argument("--plan", default=None, metavar="PLAN|SCHEDULE.json",
                       help="also report the plan's peak connector utilisation (docs/model.md, Statics)")
    stats.set_defaults(run=cmd_stats)


def _add_site(commands) -> None:
    """``state`` and ``repair``: the site part-way through a plan, and the rest of the build after faults."""
    from inchworm.cli.site import cell_option, cmd_repair, cmd_state, step_number

    state = commands.add_parser("state", help="the site after step K of a plan (time step K of a schedule), "
                                              "as a problem file")
    _add_common(state)
    state.add_argument("plan", metavar="PLAN|SCHEDULE.json")
    state.add_argument("--at", type=step_number, required=True, metavar="K")
    state.add_argument("-o", "--output", default=None, metavar="SITE.yaml", help="default: stdout")
    state.set_defaults(run=cmd_state)

    repair = commands.add_parser("repair", help="apply faults after step K and plan the rest of the build "
                                                "(docs/repair.md)")
    _add_common(repair)
    repair.add_argument("plan", metavar="PLAN|SCHEDULE.json")
    repair.add_argument("--at", type=step_number, required=True, metavar="K")
    repair.add_argument("--fail", action="append", default=[], metavar="ROBOT",
                        help="a robot (named as in the schedule's timelines) dies where it stands; repeatable")
    repair.add_argument("--fail-at", type=cell_option, action="append", default=[], metavar="X,Y,Z",
                        help="the robot holding this cell dies; repeatable")
    repair.add_argument("--jam", action="append", default=[], metavar="APERTURE",
                        help="an aperture (its number from 1, or X,Y,Z of its pose) closes; repeatable")
    repair.add_argument("--planner", choices=sorted(PLANNERS), default=DEFAULT_PLANNER)
    repair.add_argument("--time-limit", type=seconds, default=None, metavar="S")
    repair.add_argument("--memory-limit", type=megabytes, default=None, metavar="MB")
    repair.add_argument("-q", "--quiet", action="store_true", help="no progress line on a terminal")
    repair.add_argument("-o", "--output", type=output_dir, default="inchworm-repair", metavar="OUTDIR")
    repair.add_argument("--schedule", action="store_true", help="also write OUTDIR/schedule.json")
    repair.set_defaults(run=cmd_repair)


def _add_actions(commands) -> None:
    """``actions list|draw|view|check|test``: the tools for authors of packs."""
    actions = commands.add_parser("actions", help="list the actions of packs")
    actions_commands = actions.add_subparsers(dest="actions_command", required=True)
    listing = actions_commands.add_parser("list")
    listing.add_argument("--actions", nargs="+", default=list(DEFAULT_PACKS), metavar="PACK")
    listing.add_argument("--packs", action="store_true",
                         help="list the packs instead: built-in, plugin (with its distribution) or directory")
    _add_limit(listing)
    listing.set_defaults(run=cmd_actions)
    drawing = actions_commands.add_parser("draw", help="draw actions cell by cell (Markdown)")
    drawing.add_argument("names", nargs="*", metavar="ACTION")
    drawing.add_argument("--actions", nargs="+", default=list(DEFAULT_PACKS), metavar="PACK")
    _add_limit(drawing)
    drawing.set_defaults(run=cmd_draw)
    action_view = actions_commands.add_parser("view", help="show an action in 3D, every world frame it compiles to")
    action_view.add_argument("name", metavar="ACTION")
    action_view.add_argument("--actions", nargs="+", default=list(DEFAULT_PACKS), metavar="PACK")
    action_view.add_argument("--frame", type=int, default=None, metavar="K", help="only the K-th frame (from 1)")
    action_view.add_argument("--html", default=None, metavar="FILE")
    action_view.add_argument("--png", default=None, metavar="FILE")
    action_view.add_argument("--no-serve", action="store_true", help="do not start the live server")
    _add_limit(action_view)
    action_view.set_defaults(run=cmd_action_view)
    for name, room, run, what in (
            ("check", "default room", cmd_check, "lint packs: dead and redundant actions, inverses, ground operators"),
            ("test", "test room", cmd_test, "random plans judged by the simulator and unified-planning; "
                                            "the direct FDR against the translator's")):
        authoring = actions_commands.add_parser(name, help=what + " (docs/authoring.md)")
        authoring.add_argument("packs", nargs="+", metavar="PACK")
        authoring.add_argument("--problem", default=None, metavar="PROBLEM.yaml", help=f"default: the {room}")
        _add_limit(authoring)
        authoring.set_defaults(run=run)
    testing = actions_commands.choices["test"]
    testing.add_argument("--plans", type=plan_count, default=200, metavar="N", help="per variant (default 200)")
    testing.add_argument("--seed", type=int, default=0, metavar="S")
    testing.add_argument("--full-validator", action="store_true",
                         help="run unified-planning's SequentialPlanValidator on every plan (slow)")


def _add_views(commands) -> None:
    """``view`` and ``reach``: the structures and the reach map in meshcat."""
    view = commands.add_parser("view", help="show a problem and a plan in meshcat, or a repair (a directory that "
                                            "inchworm repair wrote)")
    _add_common(view)
    view.add_argument("--plan", default=None)
    view.add_argument("--html", default=None, metavar="FILE")
    view.add_argument("--mesh", default=None, metavar="FILE")
    view.add_argument("--png", default=None, metavar="FILE")
    view.add_argument("--no-serve", action="store_true", help="do not start the live server")
    view.add_argument("--statics", action="store_true",
                      help="colour the structure by connector utilisation at each step, 0 to 150 %% of capacity")
    view.set_defaults(run=cmd_view)

    reach = commands.add_parser("reach", help="the lattice points some build with these packs could ever touch")
    _add_common(reach)
    reach.add_argument("--compare", nargs="+", default=None, metavar="PACK", help="show what these packs add")
    reach.add_argument("--html", default=None, metavar="FILE")
    reach.add_argument("--png", default=None, metavar="FILE")
    reach.add_argument("--no-serve", action="store_true", help="do not start the live server")
    reach.set_defaults(run=cmd_reach)


def _add_sweep(commands) -> None:
    """The ``sweep`` command."""
    sweep = commands.add_parser("sweep", help="coverage sweeps on Dask (the paper's Figures 5 and 6)")
    sweep.add_argument("sweep", metavar="SWEEP.yaml")
    sweep.add_argument("-o", "--output", type=output_dir, required=True, metavar="DIR",
                       help="instances, results.csv, plans, figures; rerunning resumes")
    sweep.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                       help="a running Dask scheduler (default: a local cluster)")
    sweep.add_argument("--workers", type=int, default=1, metavar="N",
                       help="worker processes of the local cluster, one job each at a time (default: 1)")
    sweep.add_argument("--no-progress", action="store_true", help="no progress bar")
    sweep.set_defaults(run=cmd_sweep)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="inchworm", description="Plan self-assembly of modular lattice robots.")
    commands = parser.add_subparsers(dest="command", required=True)
    _add_plan(commands)
    _add_task_commands(commands)
    _add_site(commands)
    _add_actions(commands)
    _add_views(commands)
    _add_sweep(commands)
    return parser


def _terminate(signum: int, frame) -> None:
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # a second SIGTERM must not interrupt the cleanup
    raise Terminated()


def _run(argv: list[str] | None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as done:  # --help
        return int(done.code or 0)
    remove_stale_scratch()  # what runs killed by SIGKILL left in $TMPDIR (docs/cli.md, signals)
    with limits.using(**dict(getattr(args, "limit", []))):
        return int(args.run(args))


def main(argv: list[str] | None = None) -> int:
    """Run one command; SIGTERM raises Terminated so that every ``finally`` cleans up, then exits 143."""
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if in_main_thread else None
    try:
        return _run(argv)
    except InchwormError as error:
        print(one_line(str(error)), file=sys.stderr)
        return int(error.exit_code)
    except KeyboardInterrupt:
        print("inchworm: interrupted", file=sys.stderr)
        return int(ExitCode.INTERRUPTED)
    except Terminated:
        print("inchworm: terminated", file=sys.stderr)
        return int(ExitCode.TERMINATED)
    except BrokenPipeError:  # the reader went away (`inchworm ... | head`): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return int(ExitCode.OK)
    except Exception as error:  # one line, never a traceback; INCHWORM_DEBUG=1 shows it
        if os.environ.get("INCHWORM_DEBUG"):
            raise
        print(one_line(f"internal error: {type(error).__name__}: {error}"), file=sys.stderr)
        return int(ExitCode.INTERNAL)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
