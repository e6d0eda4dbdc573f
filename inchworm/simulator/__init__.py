"""Replays ground actions on a lattice and checks the physical rules globally after each step."""

from inchworm.simulator.lattice import (
    Replay, Robot, State, Step, StepError, apply, check_global, configuration, goal_reached,
    initial_state, replay, robot_names,
)

__all__ = ["Replay", "Robot", "State", "Step", "StepError", "apply", "check_global",
           "configuration", "goal_reached", "initial_state", "replay", "robot_names"]
