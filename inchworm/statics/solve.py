"""The linear-elastic solve of a static model: a sparse stiffness matrix, contacts by active set, joint forces.

Beams are Euler-Bernoulli 3D frame elements (OpenSees' ``elasticBeamColumn``), all one
pitch long and of one square section, so six element matrices serve every model: body or
joint, along x, y or z. Rails are fixed. A contact is pinned while the ground pushes on it:
it holds the node's three translations (friction keeps it from sliding) and no moment, so
what would tip over must be held by its joints; it is released when it would pull (the
active-set iteration below). Every beam holds all six relative motions of its ends, and
every robot of a powered structure is joined to a rail, so its stiffness is positive
definite and is factored without pivoting, in a symmetric fill-reducing order. A part
joined to no rail and resting on nothing is refused as a mechanism before that.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from scipy.sparse import coo_matrix, csc_matrix, csr_matrix
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import splu

from inchworm.dsl.physics import CAPACITY, Physics
from inchworm.errors import ExitCode, InchwormError
from inchworm.model.geometry import Cell
from inchworm.statics.frame import StaticModel

CAPACITIES = ("moment", "torsion", "shear", "tension")
TRANSLATIONS = np.array([True, True, True, False, False, False])  # what a contact holds: a face pressed flat, no moment
MAX_CONTACT_ROUNDS = 60


class StaticsError(InchwormError):
    """The frame is a mechanism: some part of it is held by nothing (a powered structure never is: a bug, exit 70)."""

    exit_code = ExitCode.INTERNAL


@lru_cache(maxsize=64)
def element_matrices(physics: Physics, scale: float, axis: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A beam along +axis: its local stiffness, its transformation, and its stiffness in world axes (read-only)."""
    local, t = local_stiffness(physics, scale), transformation(axis)
    world = t.T @ local @ t
    for matrix in (local, t, world):
        matrix.setflags(write=False)
    return local, t, world


def local_stiffness(physics: Physics, scale: float = 1.0) -> np.ndarray:
    """The 12x12 stiffness of a beam one pitch long in its local axes (u, v, w, then rotations; node i, node j)."""
    length, e, g = physics.pitch, physics.youngs_modulus * scale, physics.shear_modulus * scale
    area, inertia, torsion = physics.area, physics.inertia, physics.torsion_constant
    k = np.zeros((12, 12))
    axial, twist = e * area / length, g * torsion / length
    for i, j, value in ((0, 0, axial), (0, 6, -axial), (6, 6, axial), (3, 3, twist), (3, 9, -twist), (9, 9, twist)):
        k[i, j] = value
    b12, b6, b4, b2 = (12 * e * inertia / length ** 3, 6 * e * inertia / length ** 2,
                       4 * e * inertia / length, 2 * e * inertia / length)
    for v, r, sign in ((1, 5, 1.0), (2, 4, -1.0)):  # bending in the u-v plane (about w), then in u-w (about v)
        entries = ((v, v, b12), (v, r, sign * b6), (v, v + 6, -b12), (v, r + 6, sign * b6),
                   (r, r, b4), (r, v + 6, -sign * b6), (r, r + 6, b2),
                   (v + 6, v + 6, b12), (v + 6, r + 6, -sign * b6), (r + 6, r + 6, b4))
        for i, j, value in entries:
            k[i, j] = value
    return np.triu(k) + np.triu(k, 1).T


def rotation(axis: int) -> np.ndarray:
    """Rows: the local u, v, w of a beam along +axis in world coordinates (w in the plane of u and world z, or x)."""
    u = np.eye(3)[axis]
    helper = np.array([1.0, 0.0, 0.0]) if axis == 2 else np.array([0.0, 0.0, 1.0])
    v = np.cross(helper, u)
    v /= np.linalg.norm(v)
    return np.vstack([u, v, np.cross(u, v)])


def transformation(axis: int) -> np.ndarray:
    return np.kron(np.eye(4), rotation(axis))


def _axes(model: StaticModel, pairs: np.ndarray) -> np.ndarray:
    points = np.array(model.points, dtype=np.int64).reshape(-1, 3)
    return np.argmax(points[pairs[:, 1]] - points[pairs[:, 0]], axis=1) if len(pairs) else np.zeros(0, int)


@dataclass
class Stiffness:
    """The assembled stiffness of a model, and its factorisations by set of active contacts."""

    model: StaticModel
    physics: Physics
    matrix: csr_matrix = field(init=False)
    groups: list[tuple[np.ndarray, np.ndarray, np.ndarray, bool]] = field(init=False)  # pairs, T, k, is it joints
    rows: list[np.ndarray] = field(init=False)  # each group's indices into model.bodies or model.joints
    entries: tuple[np.ndarray, np.ndarray, np.ndarray] = field(init=False)  # (row, col, value), row by row
    parts: np.ndarray = field(init=False)  # each node's connected part of the frame
    factors: dict[frozenset[int], tuple[np.ndarray, object]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.groups, self.rows = [], []
        rows, cols, data = [], [], []
        for pairs, scale, is_joint in ((self.model.bodies, 1.0, False),
                                       (self.model.joints, self.physics.joint_stiffness, True)):
            axes = _axes(self.model, pairs)
            for axis in range(3):
                rows_of_axis = np.flatnonzero(axes == axis)
                chosen = pairs[rows_of_axis]
                if not len(chosen):
                    continue
                local, t, world = element_matrices(self.physics, scale, axis)
                dofs = np.hstack([6 * chosen[:, :1] + np.arange(6), 6 * chosen[:, 1:] + np.arange(6)])
                rows.append(np.repeat(dofs, 12, axis=1).ravel())
                cols.append(np.tile(dofs, (1, 12)).ravel())
                data.append(np.tile(world.ravel(), len(chosen)))
                self.groups.append((chosen, t, local, is_joint))
                self.rows.append(rows_of_axis)
        size = 6 * self.model.size
        join = (lambda parts: np.concatenate(parts)) if rows else (lambda parts: np.zeros(0))
        self.matrix = coo_matrix((join(data), (join(rows).astype(np.int64), join(cols).astype(np.int64))),
                                 shape=(size, size)).tocsr()
        self.matrix.sum_duplicates()  # canonical: each row's columns sorted, once each
        self.entries = (np.repeat(np.arange(size), np.diff(self.matrix.indptr)), self.matrix.indices, self.matrix.data)
        pairs = np.vstack([self.model.bodies, self.model.joints])
        graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(self.model.size,) * 2)
        self.parts = connected_components(graph, directed=False)[1]

    def factor(self, contacts: np.ndarray) -> tuple[np.ndarray, object]:
        """The free degrees of freedom when the rails are fixed and ``contacts`` pinned, and the LU of their block."""
        key = frozenset(np.flatnonzero(contacts).tolist())
        if key not in self.factors:
            _check_held(self.model, self.parts, self.model.fixed | contacts)
            held = np.repeat(self.model.fixed, 6) | (np.repeat(contacts, 6) & np.tile(TRANSLATIONS, self.model.size))
            free = np.flatnonzero(~held)
            block = self.block(~held, len(free))
            try:
                lu = splu(block, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                          options={"SymmetricMode": True}) if len(free) else None
            except RuntimeError as error:  # "Factor is exactly singular"
                raise StaticsError(f"the frame is a mechanism ({error})") from None
            self.factors[key] = (free, lu)
        return self.factors[key]

    def block(self, free: np.ndarray, count: int) -> csc_matrix:
        """The stiffness between the degrees of freedom marked ``free`` (``count`` of them)."""
        rows, cols, data = self.entries
        keep = free[rows] & free[cols]
        index = np.cumsum(free) - 1
        starts = np.concatenate([[0], np.cumsum(np.bincount(index[rows[keep]], minlength=count))])
        return csc_matrix((data[keep], index[cols[keep]], starts), shape=(count, count))  # symmetric: rows are columns


def _check_held(model: StaticModel, labels: np.ndarray, held: np.ndarray) -> None:
    """Raise ``StaticsError`` naming a robot of a part of the frame (``labels``: each node's) that no held node holds."""
    loose = np.setdiff1d(labels, labels[held])
    if len(loose):
        node = int(np.flatnonzero(labels == loose[0])[0])
        robot = model.owners[node] or "a rail"
        raise StaticsError(f"the frame is a mechanism: robot {robot} (at {model.points[node]}) and what it is joined "
                           f"to are held by no rail and rest on nothing")


@dataclass(frozen=True)
class Analysis:
    """The joints' forces (N, N·m) and utilisations; ``governing`` indexes ``CAPACITIES``."""

    model: StaticModel
    displacement: np.ndarray  # (N, 6)
    moment: np.ndarray  # (J,) bending at the joint's interface, resultant
    torsion: np.ndarray
    shear: np.ndarray
    tension: np.ndarray  # axial force, tension positive
    utilisation: np.ndarray
    governing: np.ndarray
    released: tuple[Cell, ...]  # contacts the ground would have had to pull, so left free

    @property
    def peak(self) -> float:
        return float(self.utilisation.max()) if len(self.utilisation) else 0.0

    @property
    def overloaded(self) -> bool:
        return self.peak > CAPACITY

    def worst(self) -> int | None:
        """The index of the most utilised joint, or None when there is none."""
        return int(np.argmax(self.utilisation)) if len(self.utilisation) else None

    def by_connector(self) -> dict[Cell, float]:
        """Each connector's utilisation: the largest of the joints it takes part in."""
        found: dict[Cell, float] = {}
        for (a, b), value in zip(self.model.joints, self.utilisation):
            for node in (a, b):
                cell = self.model.points[node]
                found[cell] = max(found.get(cell, 0.0), float(value))
        return found


def analyse(model: StaticModel, physics: Physics, stiffness: Stiffness | None = None) -> Analysis:
    """Displacements, joint forces and utilisations of ``model`` under its loads."""
    stiffness = stiffness if stiffness is not None else Stiffness(model, physics)
    loads = model.loads
    pressed = model.resting.copy()  # the contacts the ground pushes on: all at first
    tolerance = 1e-9 * max(physics.weight, float(np.abs(loads[:, :3]).max(initial=0.0)))
    for _ in range(MAX_CONTACT_ROUNDS):
        displacement = _displacement(stiffness, pressed, loads)
        pulled = pressed & (_reactions(stiffness, displacement, loads)[:, 2] < -tolerance)
        sunk = model.resting & ~pressed & (displacement[:, 2] < -1e-12)
        if not pulled.any() and not sunk.any():
            break
        pressed = (pressed & ~pulled) | sunk
    released = tuple(model.points[i] for i in np.flatnonzero(model.resting & ~pressed))
    return _joint_forces(model, physics, stiffness, displacement, released)


def _displacement(stiffness: Stiffness, contacts: np.ndarray, loads: np.ndarray) -> np.ndarray:
    free, lu = stiffness.factor(contacts)
    full = np.zeros(loads.size)
    if lu is not None:
        full[free] = lu.solve(loads.ravel()[free])
    if not np.isfinite(full).all():
        raise StaticsError("the frame is a mechanism (the solve is not finite)")
    return full.reshape(-1, 6)


def _reactions(stiffness: Stiffness, displacement: np.ndarray, loads: np.ndarray) -> np.ndarray:
    return (stiffness.matrix @ displacement.ravel()).reshape(-1, 6) - loads


def _joint_forces(model: StaticModel, physics: Physics, stiffness: Stiffness, displacement: np.ndarray,
                  released: tuple[Cell, ...]) -> Analysis:
    count = len(model.joints)
    forces = np.zeros((count, 12))
    for (pairs, t, local, is_joint), rows in zip(stiffness.groups, stiffness.rows):
        if not is_joint:
            continue
        ends = np.hstack([displacement[pairs[:, 0]], displacement[pairs[:, 1]]])
        forces[rows] = ends @ (local @ t).T
    tension = forces[:, 6]
    shear = np.hypot(forces[:, 1], forces[:, 2])
    torsion = np.abs(forces[:, 9])
    moment = np.hypot((forces[:, 10] - forces[:, 4]) / 2, (forces[:, 11] - forces[:, 5]) / 2)
    ratios = np.vstack([moment / physics.moment_capacity, torsion / physics.moment_capacity,
                        shear / physics.shear_capacity, np.maximum(tension, 0.0) / physics.tension_capacity])
    governing = np.argmax(ratios, axis=0) if count else np.zeros(0, int)
    utilisation = ratios.max(axis=0) if count else np.zeros(0)
    return Analysis(model, displacement, moment, torsion, shear, tension, utilisation, governing, released)
