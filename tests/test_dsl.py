"""The DSL: the lark grammar, typed specs, the soundness checks, and the docs drawn from them."""

from __future__ import annotations

import pytest

from conftest import ROOT
from inchworm.dsl.drawing import draw_all
from inchworm.dsl.expressions import LocalDirection, Vec, WorldAxis, parse
from inchworm.dsl.source import parse_yaml
from inchworm.dsl.spec import parse_spec
from inchworm.errors import InputError, Position

HERE = Position("spec.yaml", 7, 20)


def test_offsets_cells_and_directions():
    assert parse("+4u -1w", "offset", HERE) == Vec(4, 0, -1)
    assert parse("0", "offset", HERE) == Vec()
    assert parse("1..2u -1w, 5u 0..1w", "cells", HERE) == (
        Vec(1, 0, -1), Vec(2, 0, -1), Vec(5, 0, 0), Vec(5, 0, 1))
    assert parse("4u -3..0v", "cells", HERE) == tuple(Vec(4, v, 0) for v in range(-3, 1))
    assert parse("-w", "direction", HERE) == LocalDirection("w", -1)
    assert parse("z", "world_axis", HERE) == WorldAxis("z", None)
    assert parse("+x", "world_axis", HERE) == WorldAxis("x", 1)


@pytest.mark.parametrize("text, rule, column, message", [
    ("+4q", "offset", 22, "expected an offset"),
    ("4", "offset", 20, "needs a unit"),
    ("3..1u", "cells", 20, "empty range"),
    ("4u 2u", "cells", 24, "appears twice"),
    ("u+", "direction", 21, "expected a direction"),
])
def test_errors_point_at_the_character(text, rule, column, message):
    with pytest.raises(InputError) as caught:
        parse(text, rule, HERE)
    assert str(caught.value).startswith(f"spec.yaml:7:{column}: ")
    assert message in str(caught.value)


def spec_from(text: str):
    return parse_spec(parse_yaml(text, "spec.yaml"))


BASE = """\
name: hop
employable: [x]
displacement: "+1u"
supported: "1..4u -1w"
becomes: transit
"""


def test_a_spec_is_typed_and_frozen():
    spec = spec_from(BASE)
    assert spec.after_cells() == tuple(Vec(k, 0, 0) for k in range(1, 5))
    assert spec.required_free() == (Vec(4, 0, 0),)
    with pytest.raises(AttributeError):
        spec.name = "other"


@pytest.mark.parametrize("change, line, message", [
    (('supported: "1..4u -1w"', 'supported: "1..4u -2w"'), 4, "no supported cell touches"),
    (('supported: "1..4u -1w"', 'supported: "0..3u"'), 4, "cannot grip its own connectors"),
    (('displacement: "+1u"', 'displacement: "0"'), 3, "leaves the mover where it is"),
    (("becomes: transit", "becomes: solid"), 5, "must be 'transit' or 'structure'"),
    (("name: hop", "name: Hop"), 1, "must be lower case"),
    (("employable: [x]", "employable: [q]"), 2, "expected an axis"),
])
def test_unsound_or_malformed_specs_are_refused(change, line, message):
    with pytest.raises(InputError) as caught:
        spec_from(BASE.replace(*change))
    assert str(caught.value).startswith(f"spec.yaml:{line}:")
    assert message in str(caught.value)


def test_actions_doc_matches_the_pack(paper_specs):
    assert draw_all(paper_specs) in (ROOT / "docs" / "actions.md").read_text()
