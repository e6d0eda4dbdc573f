"""Every YAML 1.1 scalar form (and JSON's, for schedules) in every numeric and text field of every input file.

A case is one template file (a problem, a pack, a sweep file or a schedule) with one field's value
replaced by one form. The contract (issue 20): exit 0, or exit 2 with one ``FILE:LINE:COL: ...``
line; and a form the loader refuses whatever the field (a value that does not fit its tag, an
unsupported tag, a number over ``number_digits``) is refused at its own line and column.
Shared by tests/test_fuzz.py (in-process, and a sample through the real CLI) and benchmarks/fuzz.py.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

HUGE = 10_000  # digits of the long forms: over Python's 4,300-digit conversion limit in every base
ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"


@dataclass(frozen=True)
class Form:
    """One way to write a scalar; ``refused``: the loader must refuse it at its position, whatever the field."""

    label: str
    text: str
    refused: bool = False


def _forms(refused: bool, pairs: list[tuple[str, str]]) -> list[Form]:
    return [Form(label, text, refused) for label, text in pairs]


WRONG_TAGS = _forms(True, [
    ("!!int word", "!!int ten"), ("!!int fraction", "!!int 1.5"), ("!!int empty", "!!int ''"),
    ("!!int underscore", "!!int _"), ("!!int bare 0x", "!!int 0x"), ("!!int bad binary", "!!int 0b102"),
    ("!!int bad octal", "!!int 09"), ("!!int 0o", "!!int 0o17"), ("!!int colon", "!!int '1:'"),
    ("!!int sexagesimal 60", "!!int 1:60"), ("!!int .inf", "!!int .inf"), ("!!int yes", "!!int yes"),
    ("!!int sign", "!!int '-'"), ("!!int null", "!!int ~"), ("!!int quoted word", '!!int "ten"'),
    ("!!float word", "!!float abc"), ("!!float empty", "!!float ''"), ("!!float underscore", "!!float _"),
    ("!!float two dots", "!!float 1.2.3"), ("!!float hex", "!!float 0x10"), ("!!float yes", "!!float yes"),
    ("!!float colon", "!!float '1:'"), ("!!bool maybe", "!!bool maybe"), ("!!bool 1", "!!bool 1"),
    ("!!bool empty", "!!bool ''"), ("!!bool null", "!!bool ~"), ("!!bool quoted maybe", "!!bool 'maybe'"),
    ("!!null word", "!!null foo"), ("!!null 0", "!!null 0"), ("!!null false", "!!null false"),
    ("!!binary not base64", "!!binary not base64!"), ("!!binary base64", "!!binary aGk="),
    ("!!timestamp word", "!!timestamp bad"), ("!!timestamp date", "!!timestamp 2001-12-14"),
    ("!!seq on a scalar", "!!seq 5"), ("!!map on a scalar", "!!map x"), ("!!set", "!!set {a: null}"),
    ("!!omap", "!!omap [a: 1]"), ("!!str on a list", "!!str [1]"), ("local tag", "!thing 5"),
    ("!!python/object", "!!python/object:os.system x"), ("!!merge", "!!merge <<"), ("!!value", "!!value ="),
    ("!!int huge decimal", "!!int " + "9" * HUGE),
])
GOOD_TAGS = _forms(False, [
    ("!!int 7", "!!int 7"), ("!!int quoted", "!!int '7'"), ("!!int hex", "!!int 0x7"), ("!!float 7.0", "!!float 7.0"),
    ("!!float 7", "!!float 7"), ("!!float .inf", "!!float .inf"), ("!!bool yes", "!!bool yes"),
    ("!!bool false", "!!bool false"), ("!!null ~", "!!null ~"), ("!!null empty", "!!null ''"), ("!!str 7", "!!str 7"),
    ("!!str word", "!!str x"), ("!!str yes", "!!str yes"), ("! word", "! x"), ("!!float huge", "!!float 9" + "9" * HUGE),
    ("!!str huge hex", "!!str 0x" + "f" * HUGE),
])
NUMBERS = _forms(False, [
    ("hex", "0x6"), ("hex upper", "0X6"), ("negative hex", "-0x1F"), ("hex underscore", "0x_6"), ("hex bare", "0x_"),
    ("octal", "010"), ("octal zero", "0_"), ("0o (text in 1.1)", "0o17"), ("binary", "0b110"), ("binary bare", "0b_"),
    ("sexagesimal", "1:30"), ("sexagesimal long", "190:20:30"), ("underscores", "1_000"), ("plus", "+5"), ("zero", "0"),
    ("negative zero", "-0"), ("small", "2"), ("negative", "-3"), (".inf", ".inf"), ("-.inf", "-.inf"), ("+.inf", "+.inf"),
    (".nan", ".nan"), (".NaN", ".NaN"), ("exponent without dot", "1e3"), ("float exponent", "6.8523015e+5"),
    ("float", "1.5"), ("float whole", "6.0"), ("negative float", "-0.0"), ("sexagesimal float", "1:30.5"),
    ("dot", ".5"), ("1e999", "1.0e+999"), ("31 digits", "1" + "0" * 30),
])
TEXTS = _forms(False, [
    ("yes", "yes"), ("Off", "Off"), ("true", "true"), ("null", "null"), ("tilde", "~"), ("empty", ""),
    ("date", "2001-12-14"), ("timestamp", "2001-12-14t21:59:43.10-05:00"), ("word", "x"), ("quoted number", "'6'"),
    ("double quoted", '"y"'), ("merge key", "<<"), ("value key", "="), ("unicode", "é"), ("escape", '"\\u0000"'),
    ("line separator", '"a\\u2028b"'), ("long", "x" * 300),
])
HUGE_DIGITS = [  # 10,000+ digits in every base, plain (numbers) and quoted (text)
    Form("huge decimal", "1" + "0" * HUGE, True), Form("huge negative", "-" + "9" * HUGE, True),
    Form("huge hex", "0x" + "f" * HUGE, True), Form("huge hex digits", "0x" + "9" * HUGE, True),
    Form("huge negative hex", "-0xABCDEF" + "a" * HUGE, True), Form("huge octal", "0" + "7" * HUGE, True),
    Form("huge binary", "0b" + "1" * HUGE, True), Form("huge sexagesimal", "1" + ":59" * (HUGE // 2), True),
    Form("huge underscores", "1" + "_0" * HUGE, True), Form("huge hex underscores", "0x" + "f_" * HUGE, True),
    Form("huge float", "0." + "1" * HUGE), Form("huge float exponent", "1" * HUGE + ".0e+10"),
    Form("huge sexagesimal float", "1" + ":30" * (HUGE // 2) + ".5"), Form("huge 0o (text)", "0o" + "7" * HUGE),
    Form("huge quoted decimal", '"' + "9" * HUGE + '"'), Form("huge quoted hex", "'0x" + "f" * HUGE + "'"),
]
YAML_FORMS = WRONG_TAGS + GOOD_TAGS + NUMBERS + TEXTS + HUGE_DIGITS

JSON_FORMS = _forms(False, [
    ("0", "0"), ("1", "1"), ("-1", "-1"), ("-0", "-0"), ("2", "2"), ("float", "1.0"), ("fraction", "1.5"),
    ("exponent", "1e5"), ("1e999", "1e999"), ("-1e999", "-1E999"), ("31 digits", "1" + "0" * 30),
    ("true", "true"), ("false", "false"), ("null", "null"), ("empty string", '""'), ("word", '"x"'),
    ("hex string", '"0x10"'), ("number string", '"1"'), ("list", "[]"), ("object", "{}"), ("list of one", "[1]"),
    ("escape", '"\\u0000"'), ("lone surrogate", '"\\ud800"'), ("slash escape", '"\\/"'), ("unicode", '"é"'),
    ("long key", '{"' + "k" * 2000 + '": 1}'), ("huge float", "0." + "1" * HUGE), ("huge string", '"' + "9" * HUGE + '"'),
    ("huge exponent", "9" * HUGE + "e1"),
]) + _forms(True, [
    ("NaN", "NaN"), ("Infinity", "Infinity"), ("-Infinity", "-Infinity"), ("huge int", "1" + "0" * HUGE),
    ("huge negative int", "-" + "9" * HUGE),
])


@dataclass(frozen=True)
class Case:
    """One input: ``kind`` of file, its text, and where the replaced value starts (1-based)."""

    kind: str
    field: str
    form: Form
    text: str
    line: int
    column: int

    @property
    def name(self) -> str:
        return f"{self.kind}/{self.field}/{self.form.label}"


@dataclass(frozen=True)
class Template:
    kind: str
    text: str  # with «slot» markers
    defaults: dict[str, str]
    json: bool = False


def _block(*values: str) -> str:
    return "".join(f"\n      - {v}" for v in values)


PROBLEM = """grid: «grid»
robots: «robots»
apertures:
  - at:«aperture»
    axis: «aperture_axis»
obstacles:
  - cells:
    - «obstacle_cell»
  - box:
      min:«box_min»
      max:«box_max»
structure:
  - at:«structure»
    axis: «structure_axis»
goal:
  reach:«reach»
"""
PROBLEM_DEFAULTS = {"grid": "6", "robots": "4", "aperture_axis": "x", "structure_axis": "x",
                    "obstacle_cell": "[3, 4, 0]"}
for _slot, _cell in {"aperture": (0, 0, 1), "box_min": (4, 4, 0), "box_max": (4, 4, 1), "structure": (0, 1, 0),
                     "reach": (5, 3, 0)}.items():
    PROBLEM = PROBLEM.replace(f"«{_slot}»", _block(*(f"«{_slot}_{a}»" for a in "xyz")))
    PROBLEM_DEFAULTS.update({f"{_slot}_{a}": str(v) for a, v in zip("xyz", _cell)})
GRID_LIST = "grid:" + _block("«grid_x»", "«grid_y»", "«grid_z»").replace("      ", "  ") + """
robots: 3
apertures:
  - {at: [0, 0, 1], axis: x}
goal:
  robots:
    - at: [2, 2, 0]
      axis: «goal_axis»
  occupied:
    - [«occupied_x», 3, 0]
"""
TERRAIN = """grid: [13, 10, 7]
robots: 8
apertures:
  - {at: [0, 1, 1], axis: x}
obstacles:
  - heightmap: «heightmap»
    scale: «heightmap_scale»
  - mesh: «mesh»
    scale: «mesh_scale»
    offset:
      - «offset_x»
      - 0
      - 0
goal:
  reach: [10, 2, 0]
"""
PHYSICS_PROBLEM = """grid: [12, 3, 4]
robots: 1
apertures: [{at: [0, 0, 2], axis: x}]
structure: [{at: [4, 0, 1], axis: x}]
goal: {reach: [6, 0, 3]}
physics:
  robot_mass: «robot_mass»
  moment_capacity: «moment_capacity»
  transit_factor: «transit_factor»
"""
PHYSICS_PACK = """physics:
  section_wall: «section_wall»
  service_load: «service_load»
"""
PACK = """actions:
  - name: «name»
    description: «description»
    employable:
      - «employable»
    displacement: «displacement»
    supported: «supported»
    free: «free»
    occupied: «occupied»
    axis: «axis»
    becomes: «becomes»
    draws_robot: «draws_robot»
"""
PACK_DEFAULTS = {"name": "hop", "description": "a hop", "employable": "x", "displacement": "'+2u'",
                 "supported": "'0..3u -1w'", "free": "'2..5u'", "occupied": "'4u -1w'", "axis": "'+u'",
                 "becomes": "transit", "draws_robot": "false"}
SWEEP = """name: «name»
seed: «seed»
grid:
  - «grid»
robots:
  - «robots»
variants:
  - «variant»
planners:
  - «planner»
searches:
  - «search»
via: «via»
packs:
  - «pack»
goal:
  - kind: «goal_kind»
    cells: «goal_cells»
instances: «instances»
limits:
  time: «time»
  memory: «memory»
"""
SWEEP_DEFAULTS = {"name": "fuzz", "seed": "1", "grid": "6", "robots": "grid", "variant": "caco", "planner": "fd",
                  "search": "lama", "via": "pddl", "pack": "paper", "goal_kind": "structure", "goal_cells": "2",
                  "instances": "1", "time": "30", "memory": "4000"}
SWEEP_CELLS = """cells:
  - - «cell_grid»
    - «cell_robots»
goal: «goal»
instances: 1
limits: {time: 30, memory: 4000}
"""
SCHEDULE_DEFAULTS = {"format": '"inchworm-schedule/1"', "variant": '"caco"', "time": "1", "step": "1",
                     "robot": "«robot»", "action": "«action»", "before": "«before»", "after": "«after»",
                     "structure": "false"}

TEMPLATES = [
    Template("problem", PROBLEM, PROBLEM_DEFAULTS),
    Template("problem", GRID_LIST, {"grid_x": "6", "grid_y": "4", "grid_z": "4", "goal_axis": "x", "occupied_x": "2"}),
    Template("problem", TERRAIN, {"heightmap": "ridge.png", "heightmap_scale": "0.02", "mesh": "box.stl",
                                  "mesh_scale": "2", "offset_x": "0"}),
    Template("problem", PHYSICS_PROBLEM, {"robot_mass": "2.5", "moment_capacity": "50", "transit_factor": "1.5"}),
    Template("pack", PACK, PACK_DEFAULTS),
    Template("pack", PHYSICS_PACK, {"section_wall": "0.003", "service_load": "0"}),
    Template("sweep", SWEEP, SWEEP_DEFAULTS),
    Template("sweep", SWEEP_CELLS, {"cell_grid": "6", "cell_robots": "3", "goal": "reach-floor"}),
]


def write_terrain_files(folder: Path) -> None:
    """The files the terrain template names, beside its problem: the example heightmap and a small box mesh."""
    import trimesh

    (folder / "ridge.png").write_bytes((EXAMPLES / "ridge.png").read_bytes())
    box = trimesh.creation.box(extents=(1, 1, 1))
    box.apply_translation((4, 4, 2))
    box.export(folder / "box.stl")


def schedule_template(first_step: dict) -> Template:
    """A one-step schedule of ``first_step`` (``_entry_json`` of a real step) with every value a slot."""
    given = {**first_step, "step": "«step»", "robot": "«robot»", "action": "«action»", "before": "«before»",
             "after": "«after»", "structure": "«structure»"}
    text = ('{\n  "format": «format»,\n  "variant": «variant»,\n  "time_steps": [\n'
            '    {"time": «time», "actions": [\n      ' + json.dumps(given, ensure_ascii=False) + "\n    ]}\n  ]\n}\n")
    for slot in ("step", "robot", "action", "before", "after", "structure"):
        text = text.replace(f'"«{slot}»"', f"«{slot}»")
    defaults = dict(SCHEDULE_DEFAULTS, robot=json.dumps(first_step["robot"]), action=json.dumps(first_step["action"]),
                    before=json.dumps(first_step["before"]), after=json.dumps(first_step["after"]),
                    structure=json.dumps(first_step["structure"]))
    return Template("schedule", text, defaults, json=True)


def fill(template: Template, slot: str, value: str) -> tuple[str, int, int]:
    text = template.text
    for other, default in template.defaults.items():
        if other != slot:
            text = text.replace(f"«{other}»", default)
    at = text.index(f"«{slot}»")
    line = text.count("\n", 0, at) + 1
    column = at - (text.rfind("\n", 0, at) + 1) + 1
    return text.replace(f"«{slot}»", value), line, column


def cases(templates: list[Template]) -> list[Case]:
    """Every form in every slot of every template."""
    made = []
    for template in templates:
        forms = JSON_FORMS if template.json else YAML_FORMS
        for slot in template.defaults:
            for form in forms:
                text, line, column = fill(template, slot, form.text)
                made.append(Case(template.kind, slot, form, text, line, column))
    return made


def sample(all_cases: list[Case], per_kind: int) -> list[Case]:
    """About ``per_kind`` cases of each kind, every k-th with k prime to the number of forms, so forms and fields vary."""
    chosen = []
    for kind in dict.fromkeys(c.kind for c in all_cases):
        mine = [c for c in all_cases if c.kind == kind]
        forms = len(JSON_FORMS if kind == "schedule" else YAML_FORMS)
        step = max(1, len(mine) // per_kind)
        while math.gcd(step, forms) != 1:
            step += 1
        chosen += mine[::step]
    return chosen
