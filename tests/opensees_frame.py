"""A static model of inchworm.statics built and solved in OpenSeesPy: the reference the engine's tests and benchmark compare with.

The same nodes (lattice points times the pitch), the same supports (rails, and the contacts
pinned: translations held), ``elasticBeamColumn`` elements with a ``Linear`` transformation
whose local axes are those of ``inchworm.statics.solve.rotation``, the same nodal loads, and a
linear static analysis.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from inchworm.dsl.physics import Physics
from inchworm.statics.frame import StaticModel
from inchworm.statics.solve import rotation

try:
    import openseespy.opensees as ops
except ImportError as error:  # the wheel loads Debian's libblas3 and liblapack3 (tests/run.sh installs them)
    raise ImportError(f"openseespy is needed by the statics tests and benchmark (the 'test' extra; tests/run.sh "
                      f"installs it with libblas3 and liblapack3): {error}") from error

SYSTEMS = ("UmfPack", "SparseSYM", "SparseGEN", "BandGeneral")


class OpenSeesError(Exception):
    """OpenSees could not analyse the model (a singular stiffness: a mechanism)."""


@dataclass(frozen=True)
class OpenSeesResult:
    """Node displacements and support reactions (N, 6), and the local end forces (12 per element) of joints and bodies."""

    displacement: np.ndarray
    reactions: np.ndarray
    joint_forces: np.ndarray
    body_forces: np.ndarray
    build_seconds: float
    analyse_seconds: float


def held_nodes(model: StaticModel, released: tuple = ()) -> np.ndarray:
    """The supports of the final answer: rails, and the contacts not ``released``."""
    gone = set(released)
    return model.fixed | (model.resting & np.array([p not in gone for p in model.points], dtype=bool))


def solve_opensees(model: StaticModel, physics: Physics, held: np.ndarray, system: str = "UmfPack") -> OpenSeesResult:
    """The linear static solution of ``model``: its rails fixed, the other nodes ``held`` pinned (translations)."""
    started = time.perf_counter()
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    for tag, point in enumerate(model.points, start=1):
        ops.node(tag, *(physics.pitch * float(c) for c in point))
        if model.fixed[tag - 1]:
            ops.fix(tag, 1, 1, 1, 1, 1, 1)
        elif held[tag - 1]:
            ops.fix(tag, 1, 1, 1, 0, 0, 0)
    for axis in range(3):
        ops.geomTransf("Linear", axis + 1, *(float(c) for c in rotation(axis)[2]))
    section = (physics.area, physics.torsion_constant, physics.inertia, physics.inertia)
    points = np.array(model.points, dtype=np.int64).reshape(-1, 3)
    tags: list[list[int]] = []
    tag = 0
    for pairs, scale in ((model.joints, physics.joint_stiffness), (model.bodies, 1.0)):
        mine = []
        for i, j in pairs.tolist():
            tag += 1
            axis = int(np.argmax(points[j] - points[i]))
            area, torsion, iy, iz = section
            ops.element("elasticBeamColumn", tag, i + 1, j + 1, area, physics.youngs_modulus * scale,
                        physics.shear_modulus * scale, torsion, iy, iz, axis + 1)
            mine.append(tag)
        tags.append(mine)
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    for node, load in enumerate(model.loads, start=1):
        if load.any():
            ops.load(node, *(float(f) for f in load))
    ops.constraints("Plain")
    ops.numberer("RCM")
    ops.system(system)
    ops.test("NormDispIncr", 1e-12, 1)
    ops.algorithm("Linear")
    ops.integrator("LoadControl", 1.0)
    ops.analysis("Static")
    built = time.perf_counter()
    code = ops.analyze(1)
    analysed = time.perf_counter()
    if code != 0:
        ops.wipe()
        raise OpenSeesError(f"OpenSees analyze returned {code}")
    displacement = np.array([ops.nodeDisp(n) for n in range(1, model.size + 1)], dtype=float).reshape(-1, 6)
    ops.reactions()
    reactions = np.array([ops.nodeReaction(n) for n in range(1, model.size + 1)], dtype=float).reshape(-1, 6)
    joint, body = (np.array([ops.eleResponse(t, "localForce") for t in group], dtype=float).reshape(-1, 12)
                   for group in tags)
    ops.wipe()
    if not np.isfinite(displacement).all():
        raise OpenSeesError("OpenSees gave displacements that are not finite")
    return OpenSeesResult(displacement, reactions, joint, body, built - started, analysed - built)


def interface_forces(forces: np.ndarray) -> dict[str, np.ndarray]:
    """Moment at the midpoint, torsion, shear and tension of each joint from its local end forces (as solve.py reads them)."""
    return {"moment": np.hypot((forces[:, 10] - forces[:, 4]) / 2, (forces[:, 11] - forces[:, 5]) / 2),
            "torsion": np.abs(forces[:, 9]), "shear": np.hypot(forces[:, 1], forces[:, 2]), "tension": forces[:, 6]}
