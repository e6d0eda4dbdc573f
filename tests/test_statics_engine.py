"""The statics engine against statics by hand and against OpenSeesPy on the same frames (issue 22).

Closed forms check the cantilever and the clamped beam; OpenSeesPy (``tests/opensees_frame.py``)
checks indeterminate frames, random powered structures and the contacts' final supports.
"""

from __future__ import annotations

import random

import numpy as np
import pytest

from inchworm.dsl.physics import DEFAULT_PHYSICS, Physics
from inchworm.dsl.source import parse_yaml
from inchworm.model.geometry import Cell, Pose, neighbours
from inchworm.model.problem import Problem, parse_problem
from inchworm.model.state import Robot, State
from inchworm.statics.check import Analyser, check_states
from inchworm.statics.frame import StaticModel, static_model
from inchworm.statics.solve import Analysis, StaticsError, analyse
from opensees_frame import held_nodes, interface_forces, solve_opensees

PHYSICS = DEFAULT_PHYSICS
AGREE = 1e-6
CUBE = [((0, 0, 0), 0), ((4, 0, 0), 1), ((1, 4, 0), 0), ((0, 1, 0), 1),
        ((0, 0, 1), 2), ((4, 0, 1), 2), ((4, 4, 1), 2), ((0, 4, 1), 2),
        ((0, 0, 5), 0), ((4, 0, 5), 1), ((1, 4, 5), 0), ((0, 1, 5), 1)]  # examples/cube.yaml's pinwheel


def site(text: str) -> Problem:
    return parse_problem(parse_yaml(text, "site.yaml"))


def structure(poses: list[tuple[Cell, int]]) -> State:
    return State(tuple(Robot(f"s{i}", Pose(origin, axis).cells(), True) for i, (origin, axis) in enumerate(poses, 1)), ())


def joint_at(model: StaticModel, a: Cell, b: Cell) -> int:
    pairs = [set(model.joint_cells(i)) for i in range(len(model.joints))]
    return pairs.index({a, b})


def node_at(model: StaticModel, cell: Cell) -> int:
    return model.points.index(cell)


def assert_agrees(model: StaticModel, ours: Analysis, physics: Physics = PHYSICS) -> float:
    """Our displacements and joint forces equal OpenSees' with our final supports, to ``AGREE`` relative; the worst."""
    theirs = solve_opensees(model, physics, held_nodes(model, ours.released))
    worst = relative(ours.displacement, theirs.displacement)
    forces = interface_forces(theirs.joint_forces)
    for name in ("moment", "torsion", "shear", "tension"):
        worst = max(worst, relative(getattr(ours, name), forces[name], floor=physics.weight * physics.pitch))
    assert worst < AGREE, worst
    return worst


def relative(ours: np.ndarray, theirs: np.ndarray, floor: float = 0.0) -> float:
    scale = max(float(np.abs(theirs).max(initial=0.0)), floor, 1e-300)
    return float(np.abs(ours - theirs).max(initial=0.0)) / scale


@pytest.mark.parametrize("count", range(1, 7))
def test_cantilever_moments_are_the_weights_times_their_levers(count):
    """n robots in a row along x from a rail: the joint at x = 3.5 + 4k pitches carries the robots beyond it.

    Robot i spans x = 4 + 4i .. 7 + 4i, its weight W at its middle 5.5 + 4i, so joint k's
    moment is sum over i >= k of W (2 + 4 (i - k)) pitch, its shear (n - k) W, no torsion or tension.
    """
    problem = site(f"""
        grid: [{4 * count + 8}, 3, 4]
        robots: 0
        apertures: [{{at: [0, 0, 2], axis: x}}]
        goal: {{reach: [{4 * count + 6}, 0, 2]}}
    """)
    model = static_model(problem, structure([((4 + 4 * i, 0, 1), 0) for i in range(count)]), PHYSICS)
    ours = analyse(model, PHYSICS)
    weight, pitch = PHYSICS.weight, PHYSICS.pitch
    for k in range(count):
        joint = joint_at(model, (3 + 4 * k, 0, 1), (4 + 4 * k, 0, 1))
        expected = sum(weight * (2 + 4 * (i - k)) * pitch for i in range(k, count))
        assert ours.moment[joint] == pytest.approx(expected, rel=1e-9)
        assert ours.shear[joint] == pytest.approx((count - k) * weight, rel=1e-9)
        assert abs(ours.torsion[joint]) + abs(ours.tension[joint]) < 1e-9 * weight
    assert_agrees(model, ours)


def test_a_rider_beside_the_beam_twists_and_bends_it_by_its_offset():
    """A transit robot lying beside the tip robot, one pitch off the beam's axis in y.

    Its weight F = 1.5 W (transit_factor) at its centre, x = 13.5 pitches, y = 1: the root joint
    (x = 3.5) gains F (13.5 - 3.5) pitch of bending and F pitch of torsion, and F of shear.
    """
    problem = site("""
        grid: [20, 3, 4]
        robots: 0
        apertures: [{at: [0, 0, 2], axis: x}]
        goal: {reach: [18, 0, 2]}
    """)
    beam = structure([((4, 0, 1), 0), ((8, 0, 1), 0), ((12, 0, 1), 0)])
    rider = Robot("t1", Pose((12, 1, 1), 0).cells(), False)
    model = static_model(problem, State(beam.robots + (rider,), ()), PHYSICS)
    ours = analyse(model, PHYSICS)
    weight, pitch, load = PHYSICS.weight, PHYSICS.pitch, PHYSICS.transit_factor * PHYSICS.weight
    root = joint_at(model, (3, 0, 1), (4, 0, 1))
    own = sum(weight * (2 + 4 * i) * pitch for i in range(3))
    assert ours.moment[root] == pytest.approx(own + load * 10 * pitch, rel=1e-9)
    assert ours.torsion[root] == pytest.approx(load * pitch, rel=1e-9)
    assert ours.shear[root] == pytest.approx(3 * weight + load, rel=1e-9)
    assert_agrees(model, ours)


def test_clamped_beam_between_two_rails_matches_the_closed_form():
    """One robot between two rails, x = 4..7 pitches, both rails' ends (x = 3 and 8) clamped: a fixed-fixed beam.

    Span L = 5 pitches, uniform EI (joint stiffness 1). Its nodal loads P at a from the left end
    (b = L - a) give (Roark, fixed-fixed beam, concentrated load) the left end's moment
    M_A = P a b^2 / L^2 and reaction R_A = P b^2 (3a + b) / L^3, so the moment at the root
    joint's midpoint x = L/10 is sum R_A x - M_A, its shear sum R_A; the deflection at x <= a is
    P b^2 x^2 (3aL - (3a + b) x) / (6 EI L^3) (mirrored for x > a), summed over the loads.
    Euler-Bernoulli elements loaded at their nodes are exact at the nodes.
    """
    problem = site("""
        grid: [12, 3, 5]
        robots: 0
        apertures: [{at: [0, 0, 3], axis: x}, {at: [8, 0, 3], axis: x}]
        goal: {reach: [6, 0, 3]}
    """)
    model = static_model(problem, structure([((4, 0, 2), 0)]), PHYSICS)
    ours = analyse(model, PHYSICS)
    pitch, ei = PHYSICS.pitch, PHYSICS.youngs_modulus * PHYSICS.inertia
    span = 5 * pitch
    loads = [(-model.loads[node_at(model, (x, 0, 2)), 2], (x - 3) * pitch) for x in range(4, 8)]

    def deflection(x: float) -> float:
        total = 0.0
        for p, a in loads:
            b = span - a
            if x <= a:
                total += p * b ** 2 * x ** 2 * (3 * a * span - (3 * a + b) * x) / (6 * ei * span ** 3)
            else:
                total += p * a ** 2 * (span - x) ** 2 * (3 * b * span - (3 * b + a) * (span - x)) / (6 * ei * span ** 3)
        return total

    reaction = sum(p * (span - a) ** 2 * (3 * a + span - a) / span ** 3 for p, a in loads)
    end_moment = sum(p * a * (span - a) ** 2 / span ** 2 for p, a in loads)
    root = joint_at(model, (3, 0, 2), (4, 0, 2))
    assert reaction == pytest.approx(PHYSICS.weight / 2, rel=1e-12)
    assert ours.shear[root] == pytest.approx(reaction, rel=1e-9)
    assert ours.moment[root] == pytest.approx(abs(reaction * span / 10 - end_moment), rel=1e-9)
    for x in range(4, 8):
        assert -ours.displacement[node_at(model, (x, 0, 2)), 2] == pytest.approx(deflection((x - 3) * pitch), rel=1e-9)
    assert_agrees(model, ours)


def cube_site(lifted: bool) -> tuple[Problem, State]:
    """The 12-robot cube next to the rail: on the floor (its bottom square rests), or hanging from a rail at z = 2."""
    z = 2 if lifted else 0
    problem = site(f"""
        grid: [10, 6, {z + 7}]
        robots: 0
        apertures: [{{at: [0, 0, {z + 1}], axis: x}}]
        goal: {{reach: [9, 0, 0]}}
    """)
    return problem, structure([((4 + o[0], o[1], z + o[2]), axis) for o, axis in CUBE])


@pytest.mark.parametrize("lifted", [True, False])
def test_cube_frame_agrees_with_opensees(lifted):
    problem, state = cube_site(lifted)
    model = static_model(problem, state, PHYSICS)
    assert len(model.bodies) == 36 and len(model.joints) == 17  # 4 in each square, 8 at the posts, the rail
    assert model.resting.sum() == (0 if lifted else 16)
    ours = analyse(model, PHYSICS)
    assert ours.released == ()
    assert_agrees(model, ours)
    stiff = Physics(joint_stiffness=0.05)
    assert_agrees(static_model(problem, state, stiff), analyse(static_model(problem, state, stiff), stiff), stiff)


def random_structure(rng: random.Random, problem: Problem, count: int) -> State:
    """``count`` robots placed one by one, each beside what stands already (the rail first): a powered structure."""
    size = problem.size
    touching = sorted(problem.anchors)
    taken = set(touching) | problem.obstacles
    poses: list[tuple[Cell, int]] = []
    while len(poses) < count:
        base = rng.choice(touching)
        start = rng.choice(neighbours(base))
        axis, back = rng.randrange(3), rng.randrange(4)
        origin = tuple(start[i] - (back if i == axis else 0) for i in range(3))
        cells = Pose(origin, axis).cells()
        if any(c in taken or not all(0 <= c[i] < size[i] for i in range(3)) for c in cells):
            continue
        poses.append((origin, axis))
        taken.update(cells)
        touching.extend(cells)
    return structure(poses)


@pytest.mark.parametrize("seed", range(6))
def test_random_powered_structures_agree_with_opensees(seed):
    rng = random.Random(seed)
    problem = site("""
        grid: [14, 10, 10]
        robots: 0
        apertures: [{at: [0, 4, 1], axis: x}]
        obstacles: [{box: {min: [8, 0, 0], max: [9, 9, 2]}}]
        goal: {reach: [13, 0, 0]}
    """)
    state = random_structure(rng, problem, 10 + 5 * seed)
    model = static_model(problem, state, PHYSICS)
    ours = analyse(model, PHYSICS)
    assert_agrees(model, ours)
    held = held_nodes(model, ours.released)
    theirs = solve_opensees(model, PHYSICS, held)
    assert (theirs.reactions[model.resting & held, 2] > -1e-9 * PHYSICS.weight).all()  # the ground only pushes
    assert (ours.displacement[model.resting & ~held, 2] > -1e-12).all()  # and what it lets go of lifts


def test_a_contact_the_ground_would_pull_is_released_and_the_rest_agree_with_opensees():
    """A beam from the rail, a post on the floor at its tip, a robot overhanging from the post's top.

    Under their own weight the post's foot is pressed; pull the overhang up by 20 robots' weight
    and the ground would have to pull the foot down, so that contact is released and the rail
    carries it all. Either way, our final supports give OpenSees' answer.
    """
    problem = site("""
        grid: [16, 3, 6]
        robots: 0
        apertures: [{at: [0, 0, 2], axis: x}]
        goal: {reach: [15, 0, 2]}
    """)
    state = structure([((4, 0, 1), 0), ((8, 0, 0), 2), ((9, 0, 3), 0)])
    analyser = Analyser(problem, PHYSICS)
    resting = analyser.analyse(state)
    model = resting.model
    foot = node_at(model, (8, 0, 0))
    assert np.flatnonzero(model.resting).tolist() == [foot]
    assert resting.released == ()
    assert_agrees(model, resting)
    pulled = analyser.analyse(state, {(12, 0, 3): -20 * PHYSICS.weight})
    assert pulled.released == ((8, 0, 0),)
    assert pulled.displacement[foot, 2] > 0
    loaded = pulled.model
    everything = solve_opensees(loaded, PHYSICS, loaded.fixed | loaded.resting)
    assert everything.reactions[foot, 2] < 0  # held, the ground would pull
    assert_agrees(loaded, pulled)


def test_a_floating_robot_is_a_mechanism():
    problem = site("""
        grid: [12, 3, 5]
        robots: 0
        apertures: [{at: [0, 0, 1], axis: x}]
        goal: {reach: [11, 0, 0]}
    """)
    state = structure([((4, 0, 0), 0), ((4, 2, 3), 0)])
    with pytest.raises(StaticsError, match="mechanism: robot s2") as raised:
        analyse(static_model(problem, state, PHYSICS), PHYSICS)
    assert raised.value.__cause__ is None and raised.value.__context__ is None
    with pytest.raises(StaticsError, match="mechanism"):
        check_states(problem, [state], PHYSICS)


def test_a_robot_lifted_off_the_floor_is_a_mechanism():
    """A robot lying on the floor joined to nothing: its pins do not hold its roll, nor anything once pulled up."""
    problem = site("""
        grid: [12, 6, 5]
        robots: 0
        apertures: [{at: [0, 0, 1], axis: x}]
        goal: {reach: [11, 0, 0]}
    """)
    state = structure([((4, 0, 0), 0), ((4, 3, 0), 0)])
    analyser = Analyser(problem, PHYSICS)
    with pytest.raises(StaticsError, match="mechanism"):
        analyser.analyse(state)
    with pytest.raises(StaticsError, match="mechanism") as raised:
        analyser.analyse(state, {(5, 3, 0): -10 * PHYSICS.weight, (6, 3, 0): -10 * PHYSICS.weight})
    assert raised.value.__cause__ is None
