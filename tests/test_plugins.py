"""Plugin packs: a distribution declaring an ``inchworm.packs`` entry point, installed in a throwaway venv."""

from __future__ import annotations

import shutil
import site
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from conftest import EXAMPLES, ROOT, assert_refused
from inchworm.errors import ExitCode

PLUGIN = ROOT / "tests" / "plugin_pack"


@pytest.fixture(scope="module")
def plugin_python(tmp_path_factory) -> Path:
    """A venv that sees the test venv's packages (inchworm included) and has the plugin installed, no network."""
    root = tmp_path_factory.mktemp("plugin")
    source = root / "source"
    shutil.copytree(PLUGIN, source)  # the build writes build/ and egg-info beside the sources
    venv = root / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    purelib = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                             capture_output=True, text=True, check=True).stdout.strip()
    ours = [p for p in {*site.getsitepackages(), sysconfig.get_paths()["purelib"]} if Path(p).is_dir()]
    lines = "".join(f"import site; site.addsitedir({p!r})\n" for p in ours)
    (Path(purelib) / "_test_venv_packages.pth").write_text(lines)
    subprocess.run([str(python), "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation", "--no-index",
                    str(source)], check=True, capture_output=True)
    return python


def _inchworm(python: Path, *args, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([str(python), "-m", "inchworm.cli.main", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


@pytest.mark.slow
def test_packs_list_says_where_each_pack_comes_from(plugin_python, tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    shutil.copy(PLUGIN / "inchworm_stride" / "stride.yaml", mine / "stride.yaml")
    result = _inchworm(plugin_python, "actions", "list", "--packs", "--actions", mine)
    assert result.returncode == ExitCode.OK, result.stderr
    rows = {line.split()[0]: line for line in result.stdout.splitlines()}
    assert set(rows) == {"paper", "bridge", "stride", "mine"}
    assert rows["paper"].split()[1] == "built-in"
    assert " plugin inchworm-stride 0.3.1 " in rows["stride"] and "1 actions" in rows["stride"]
    assert rows["stride"].rstrip().endswith("inchworm_stride")
    assert "site-packages" in rows["stride"]
    assert rows["mine"].split()[1] == "directory" and rows["mine"].endswith(str(mine))


@pytest.mark.slow
def test_a_plugin_pack_is_usable_as_actions_name(plugin_python, tmp_path):
    listed = _inchworm(plugin_python, "actions", "list", "--actions", "paper", "stride")
    assert listed.returncode == ExitCode.OK, listed.stderr
    assert any(line.startswith("stride ") for line in listed.stdout.splitlines())
    planned = _inchworm(plugin_python, "plan", EXAMPLES / "reach6.yaml", "--actions", "paper", "stride",
                        "-o", tmp_path / "out")
    assert planned.returncode == ExitCode.OK, planned.stderr
    assert "(:action stride_" in (tmp_path / "out" / "domain.pddl").read_text()


def test_without_the_plugin_the_name_is_unknown(cli):
    assert_refused(cli("actions", "list", "--actions", "stride"), "stride:1:1", "no such action pack")


@pytest.mark.slow
@pytest.mark.fd
def test_actions_test_on_the_plugin_pack(plugin_python):
    """The pack published as a package: 200 random plans per variant, every verdict agreeing."""
    result = _inchworm(plugin_python, "actions", "test", "paper", "stride")
    assert result.returncode == ExitCode.OK, result.stdout + result.stderr
    rows = [line for line in result.stdout.splitlines() if line.split(" ")[0] in ("caco", "ncaco", "canco", "ncanco")]
    assert len(rows) == 4 and all(" 200 plans (" in row and "every verdict agrees" in row for row in rows)
    assert result.stdout.splitlines()[-1].startswith("every verdict agrees")
