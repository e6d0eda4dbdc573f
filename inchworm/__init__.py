"""inchworm: a declarative action DSL and planning toolkit for modular lattice robots."""

__version__ = "0.1.0"
