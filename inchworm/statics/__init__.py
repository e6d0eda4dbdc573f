"""Statics: each state of a build as a space frame, solved, its connectors checked against their capacities.

``frame`` builds the static model of a state, ``solve`` assembles and solves it, ``check``
runs it over a plan (docs/model.md, "Statics").
"""
