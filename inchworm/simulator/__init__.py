"""Replays ground actions on a lattice and checks the physical rules globally after each step.

The state it replays (``Robot``, ``State``, ``Step``) is the model's (``inchworm.model.state``),
re-exported here for the API.
"""

from inchworm.model.state import (
    Robot, State, Step, StepError, goal_reached, initial_state, physical_key,
)
from inchworm.simulator.lattice import Replay, apply, check_global, replay

__all__ = ["Replay", "Robot", "State", "Step", "StepError", "apply", "check_global",
           "goal_reached", "initial_state", "physical_key", "replay"]
