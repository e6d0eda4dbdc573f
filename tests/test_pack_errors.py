"""A pack with an error is refused: one line ``FILE:LINE:COL: message``, exit code 2, no
traceback, nothing written, whichever command loads it."""

from __future__ import annotations

import pytest

from conftest import EXAMPLES, assert_refused

HOP = """\
name: hop
description: Two connectors forward at once.
employable: [x, y]
displacement: "+2u"
supported: "2..5u -1w"
becomes: transit
"""


@pytest.mark.parametrize("text, location, fragment", [
    # bad expressions: the column points at the offending character inside the quotes
    (HOP.replace('"+2u"', '"+2u +1q"'), "4:22", "expected an offset such as '+4u -1w', found 'q'"),
    (HOP.replace('"2..5u -1w"', '"5..2u -1w"'), "5:13", "empty range 5..2: write the low end first"),
    (HOP.replace('"+2u"', '"+2"'), "4:17", "'2' needs a unit: u, v or w"),
    (HOP.replace('"2..5u -1w"', '"2..5u -1w -2w"'), "5:25", "the unit 'w' appears twice"),
    (HOP.replace("[x, y]", "[x, q]"), "3:17", "expected an axis such as 'x' or '+z'"),
    # unknown and missing fields, bad values
    (HOP + "colour: red\n", "7:1", "unknown field 'colour' in an action"),
    (HOP.replace("employable: [x, y]\n", ""), "1:1", "an action needs the field 'employable'"),
    (HOP.replace("becomes: transit", "becomes: gone"), "6:10", "becomes must be 'transit' or 'structure'"),
    (HOP.replace("name: hop", "name: Hop"), "1:7", "action name 'Hop' must be lower case"),
    (HOP + "draws_robot: true\n", "3:1", "an action that draws a robot is employed at apertures only"),
    # unsound specs: the local checks could not imply the global rules
    (HOP.replace('"+2u"', '"+1w"').replace('"2..5u -1w"', '"0..3u -1w"'), "5:13",
     "no supported cell touches the mover's final cells"),
    (HOP.replace('"2..5u -1w"', '"2..5u -1w, 1u"'), "5:13", "a mover cannot grip its own connectors"),
    (HOP.replace('"2..5u -1w"', '"2..5u -1w, 5u"'), "5:13", "a gripped cell lies where the mover ends up"),
    (HOP + 'free: "2..3u -1w"\n', "7:8", "a cell cannot be both free and gripped"),
    (HOP.replace('"+2u"', '"0"'), "4:16", "the action leaves the mover where it is"),
    # bad YAML
    (HOP.replace("[x, y]", "[x, y"), "4:13", "malformed YAML"),
    (HOP + "name: hop2\n", "7:1", "duplicate key 'name'"),
    ("", "1:1", "the file is empty"),
])
@pytest.mark.slow
def test_a_bad_spec_is_refused_where_it_is_wrong(text, location, fragment, cli, write_file, tmp_path):
    write_file("mypack/hop.yaml", text)
    problem = EXAMPLES / "reach6.yaml"
    for command in (["actions", "list"], ["compile", problem, "-o", "out"]):
        result = cli(*command, "--actions", "paper", "./mypack", cwd=tmp_path)
        assert_refused(result, f"mypack/hop.yaml:{location}", fragment)
    assert not (tmp_path / "out").exists(), "nothing is written for a bad pack"


def test_plan_refuses_a_bad_pack_before_planning(cli, write_file, tmp_path):
    write_file("mypack/hop.yaml", HOP.replace('"+2u"', '"+2u +1q"'))
    result = cli("plan", EXAMPLES / "reach6.yaml", "--actions", "paper", "bridge", "./mypack", "-o", "out",
                 cwd=tmp_path)
    assert_refused(result, "mypack/hop.yaml:4:22", "expected an offset")
    assert not (tmp_path / "out").exists()


def test_a_user_pack_cannot_redefine_a_paper_action(cli, write_file, tmp_path):
    write_file("mypack/traverse.yaml", HOP.replace("name: hop", "name: traverse"))
    result = cli("compile", EXAMPLES / "reach6.yaml", "--actions", "paper", "./mypack", "-o", "out", cwd=tmp_path)
    line = assert_refused(result, "mypack/traverse.yaml:1:7", "action 'traverse' is already defined at ")
    assert line.endswith("paper/traverse.yaml:1:7"), line


def test_a_user_pack_cannot_redefine_a_bridge_action(cli, write_file, tmp_path):
    write_file("mypack/mount.yaml", HOP.replace("name: hop", "name: mount"))
    result = cli("actions", "list", "--actions", "paper", "bridge", "./mypack", cwd=tmp_path)
    line = assert_refused(result, "mypack/mount.yaml:1:7", "action 'mount' is already defined at ")
    assert line.endswith("bridge/mount.yaml:1:7"), line


def test_two_user_packs_clash(cli, write_file, tmp_path):
    write_file("a/hop.yaml", HOP)
    write_file("b/jump.yaml", HOP)
    result = cli("actions", "list", "--actions", "paper", "./a", "./b", cwd=tmp_path)
    assert_refused(result, "b/jump.yaml:1:7", "action 'hop' is already defined at a/hop.yaml:1:7")


def test_a_clash_inside_one_file_of_many_actions(cli, write_file, tmp_path):
    listed = "actions:\n" + "".join("  " + line + "\n" for line in HOP.splitlines()).replace("  name", "- name", 1)
    write_file("mypack/two.yaml", listed + listed.replace("actions:\n", ""))
    result = cli("actions", "list", "--actions", "./mypack", cwd=tmp_path)
    assert_refused(result, "mypack/two.yaml:8:9", "action 'hop' is already defined at mypack/two.yaml:2:9")


def test_an_empty_or_missing_pack(cli, tmp_path):
    (tmp_path / "empty").mkdir()
    assert_refused(cli("actions", "list", "--actions", "paper", "./empty", cwd=tmp_path), "empty:1:1", "holds no .yaml files")
    assert_refused(cli("actions", "list", "--actions", "paper", "nosuch", cwd=tmp_path), "nosuch:1:1", "no such action pack")


def test_a_good_user_pack_on_top_of_paper_and_bridge(cli, write_file, tmp_path):
    write_file("mypack/hop.yaml", HOP)
    result = cli("actions", "list", "--actions", "paper", "bridge", "./mypack", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines()[-2].startswith("hop ")
    assert "83 lifted operators" in result.stdout  # 79 of paper + bridge, and hop in 4 frames
