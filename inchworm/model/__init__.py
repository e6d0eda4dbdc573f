"""The lattice world: geometry, problems, and the grounding of action specs (one semantics)."""
