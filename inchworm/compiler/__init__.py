"""Compilers from grounded specs to planner inputs: PDDL (four variants) and FDR."""
