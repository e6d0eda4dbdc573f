"""Cell-by-cell drawings of action specs in the mover's local frame, as Markdown."""

from __future__ import annotations

from inchworm.dsl.expressions import Vec
from inchworm.dsl.spec import ActionSpec

LEGEND = ("`m` mover before, `A` mover after, `#` both, `S` must hold a supported connector, "
          "`O` must hold any connector, `f` must be free (swept), `1` marks connector 1 (before and after), "
          "`.` not read")


def _symbol(cell: Vec, spec: ActionSpec) -> str:
    before, after = spec.before_cells(), spec.after_cells()
    if cell in spec.supported:
        return "S"
    if cell in spec.occupied:
        return "O"
    mark = "#" if cell in before and cell in after else "m" if cell in before else "A" if cell in after else ""
    if mark:
        first = (before and cell == before[0]) or cell == after[0]
        return mark + ("1" if first else "")
    if cell in spec.free:
        return "f"
    return "."


def _plane(spec: ActionSpec, cells: list[Vec], across: str, up: str, fixed: dict[str, int]) -> list[str]:
    """Rows of one plane: ``across`` grows to the right, ``up`` upwards."""
    get = lambda c, k: getattr(c, k)  # noqa: E731
    a_values = [get(c, across) for c in cells]
    u_values = [get(c, up) for c in cells]
    a_range = range(min(a_values) - 1, max(a_values) + 2)
    rows = []
    for level in range(max(u_values) + 1, min(u_values) - 2, -1):
        symbols = []
        for a in a_range:
            cell = Vec(**{across: a, up: level, **fixed})
            symbols.append(f"{_symbol(cell, spec):<3}")
        rows.append(f"{up}={level:+d} | " + "".join(symbols).rstrip())
    rows.append("       " + "".join(f"{a:<+3d}" for a in a_range).rstrip() + f"  ({across})")
    return rows


def draw(spec: ActionSpec) -> str:
    cells = list(spec.before_cells() + spec.after_cells() + spec.free + spec.supported + spec.occupied)
    views: list[tuple[str, list[str]]] = []
    if all(c.v == 0 for c in cells):
        views.append(("side view, u right, w up", _plane(spec, cells, "u", "w", {"v": 0})))
    else:
        for w in sorted({c.w for c in cells}, reverse=True):
            layer = [c for c in cells if c.w == w]
            views.append((f"top view of layer w={w:+d}, u right, v up", _plane(spec, layer, "u", "v", {"w": w})))
    text = [f"### {spec.name}", "", spec.description.strip(), ""]
    employable = "at apertures" if spec.draws_robot else ", ".join(
        ("" if a.sign is None else "+-"[a.sign < 0]) + a.axis for a in spec.employable)
    becomes = "structure" if spec.becomes_structure else "transit"
    text.append(f"Employable: {employable}. The robot ends as **{becomes}**."
                + (" Draws a robot from outside." if spec.draws_robot else ""))
    text.append("")
    for title, rows in views:
        text += [f"{title}:", "", "```", *rows, "```", ""]
    return "\n".join(text)


def draw_all(specs: tuple[ActionSpec, ...]) -> str:
    return "\n".join([f"Legend: {LEGEND}.", ""] + [draw(s) for s in specs])
