"""``view``, ``reach`` and ``actions view``: scenes in meshcat, standalone pages and PNGs."""

from __future__ import annotations

import argparse
from pathlib import Path

from inchworm.cli.options import UsageError, load_task
from inchworm.dsl.packs import DEFAULT_PACKS


def cmd_view(args: argparse.Namespace) -> int:
    if Path(args.problem).is_dir():
        return _view_repair(args)
    from inchworm.viewer.command import view

    return view(load_task(args), args.plan, args.html, args.mesh, args.png, args.no_serve, args.statics)


def _view_repair(args: argparse.Namespace) -> int:
    """``view DIR``: the repair ``inchworm repair`` wrote there; its repair.json names the problem, plans and packs."""
    from inchworm.viewer.repair import view_repair

    given = [option for option, value in (("--plan", args.plan), ("--mesh", args.mesh),
                                          ("--actions", tuple(args.actions) != DEFAULT_PACKS),
                                          ("--variant", args.variant != "caco")) if value]
    if given:
        raise UsageError(f"inchworm view: error: {given[0]} does not go with a repair directory: its repair.json "
                         "names the problem, the plans, the packs and the variant")
    if args.statics:
        raise UsageError("inchworm view: error: --statics does not go with a repair directory: view its site.yaml "
                         "and plan.txt with --statics instead")
    return view_repair(args.problem, args.html, args.png, args.no_serve)


def cmd_reach(args: argparse.Namespace) -> int:
    from inchworm.viewer.reach_scene import reach_command

    return reach_command(args.problem, args.actions, args.variant, args.compare, args.html, args.png, args.no_serve)


def cmd_action_view(args: argparse.Namespace) -> int:
    from inchworm.viewer.action_command import view_action

    return view_action(tuple(args.actions), args.name, args.html, args.png, args.frame, args.no_serve)
