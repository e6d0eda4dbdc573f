"""Coverage sweeps on Dask (the paper's Figures 5 and 6): ``inchworm sweep SWEEP.yaml -o DIR``.

Stages, one module each: ``spec`` (the sweep file), ``instances`` (problem files from the
seed), ``jobs`` (one planner run each, keyed by a stable id), ``child`` and ``worker`` (one
job under its limits), ``results`` (the CSV), ``runner`` (Dask), ``plots`` (the figures).
Nothing here imports Dask or matplotlib until a sweep runs.
"""
