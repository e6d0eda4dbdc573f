"""inchworm: a declarative action DSL and planning toolkit for modular lattice robots.

The Python API (see docs/api.md): ``inchworm.load(problem, actions, variant)`` gives a
``Task``; ``task.plan()`` a ``PlanResult``.
"""

from inchworm.errors import InchwormError, InputError, LimitError, NoPlanError, PlannerError, PlanRejected
from inchworm.task import PlanResult, Task, load

__version__ = "0.1.0"

__all__ = ["InchwormError", "InputError", "LimitError", "NoPlanError", "PlanRejected", "PlanResult",
           "PlannerError", "Task", "load"]
