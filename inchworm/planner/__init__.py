"""Runs Fast Downward (from PyPI's up-fast-downward) as a subprocess, with limits."""

from inchworm.planner.fast_downward import SEARCHES, PlannerResult, driver_path, run_planner

__all__ = ["SEARCHES", "PlannerResult", "driver_path", "run_planner"]
