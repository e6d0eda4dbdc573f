"""Authoring action packs: lint them (``actions check``) and test them differentially (``actions test``).

Above the API facade (``inchworm.task``): it uses the compiler, the simulator and the
reachability relaxation, and adds no semantics of its own (docs/authoring.md).
"""
