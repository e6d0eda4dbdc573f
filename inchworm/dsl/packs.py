"""Action packs: directories of YAML specs, built in (``inchworm/actions``), from plugins, or the user's own.

A plugin is an installed distribution declaring an entry point in the group
``inchworm.packs``: its name is the pack's name, its value a module whose directory holds
the YAML specs (docs/api.md, "Plugin packs").
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import metadata, resources, util
from pathlib import Path

from inchworm.dsl.source import load_yaml, mapping, sequence
from inchworm.dsl.spec import ActionSpec, parse_spec
from inchworm.errors import InputError, Position, quote
from inchworm.files import exists
from inchworm.dsl.physics import Overrides, parse_physics

DEFAULT_PACKS = ("paper",)
PLUGIN_GROUP = "inchworm.packs"


@dataclass(frozen=True)
class Pack:
    """A pack of action specs: where it comes from and the actions it holds."""

    name: str
    path: Path
    actions: tuple[ActionSpec, ...]
    origin: str = "directory"  # "built-in", "plugin DIST VERSION", "directory" or "file"
    physics: Overrides = ()  # a file holding only ``physics:`` sets the pack's robot (dsl/physics.py)


def builtin_packs() -> list[str]:
    root = resources.files("inchworm.actions")
    return sorted(p.name for p in root.iterdir() if p.is_dir() and not p.name.startswith("_"))


def plugin_packs() -> dict[str, metadata.EntryPoint]:
    """The packs installed distributions declare, by name (the first of a name wins)."""
    found: dict[str, metadata.EntryPoint] = {}
    for entry in metadata.entry_points(group=PLUGIN_GROUP):
        found.setdefault(entry.name, entry)
    return found


def _plugin_origin(entry: metadata.EntryPoint) -> str:
    dist = entry.dist
    return f"plugin {dist.name} {dist.version}" if dist is not None else "plugin"


def _plugin_path(entry: metadata.EntryPoint) -> Path:
    where = Position(entry.name, 1, 1)
    try:
        spec = util.find_spec(entry.module)
    except (ImportError, ValueError) as error:
        raise InputError(where, f"{_plugin_origin(entry)} names module {quote(entry.module)}, which cannot "
                                f"be imported: {error}") from None
    if spec is None or spec.origin is None or not Path(spec.origin).exists():
        raise InputError(where, f"{_plugin_origin(entry)} names module {quote(entry.module)}, which is not installed")
    return Path(spec.origin).parent


def _resolve(reference: str) -> tuple[Path, str]:
    """Where a pack's specs are, and where the pack comes from."""
    path = Path(reference)
    if exists(path):
        return path, "directory" if path.is_dir() else "file"
    if reference in builtin_packs():
        return Path(str(resources.files("inchworm.actions").joinpath(reference))), "built-in"
    plugins = plugin_packs()
    if reference in plugins:
        return _plugin_path(plugins[reference]), _plugin_origin(plugins[reference])
    known = ", ".join(builtin_packs() + sorted(set(plugins) - set(builtin_packs())))
    raise InputError(Position(reference, 1, 1), f"no such action pack (known: {known}; or give a directory)")


def _files(path: Path) -> list[Path]:
    if not path.is_dir():  # a file, a device such as /dev/null or a pipe: read as one YAML file
        return [path]
    try:
        files = sorted(p for p in path.iterdir() if p.suffix in (".yaml", ".yml") and not p.is_dir())
    except OSError as error:
        raise InputError(Position(str(path), 1, 1), f"cannot read this action pack: {error.strerror}") from None
    if not files:
        raise InputError(Position(str(path), 1, 1), "this action pack holds no .yaml files")
    return files


def load_pack(reference: str) -> Pack:
    """A pack from a built-in or plugin name, a directory of YAML files, or one YAML file.

    A file holds one action, a list of them under ``actions:``, or the pack's ``physics:``.
    """
    path, origin = _resolve(reference)
    specs: list[ActionSpec] = []
    physics: Overrides = ()
    for file in _files(path):
        root = load_yaml(file)
        if isinstance(root.value, dict) and "physics" in root.value:
            physics += parse_physics(mapping(root, required=("physics",), what="a physics file")["physics"])
        elif isinstance(root.value, dict) and "actions" in root.value:
            items = mapping(root, required=("actions",), what="an action file")
            specs.extend(parse_spec(n) for n in sequence(items["actions"], "actions"))
        else:
            specs.append(parse_spec(root))
    named = origin not in ("directory", "file")
    name = reference if named else path.name if path.is_dir() else path.stem
    return Pack(name, path, tuple(specs), origin, physics)


def available_packs(references: tuple[str, ...] | list[str] = ()) -> list[Pack]:
    """Every built-in and plugin pack, then those ``references`` name that are neither."""
    names = builtin_packs() + sorted(set(plugin_packs()) - set(builtin_packs()))
    return [load_pack(r) for r in names + [r for r in references if r not in names]]


def load_actions(references: tuple[str, ...] | list[str] = DEFAULT_PACKS) -> tuple[ActionSpec, ...]:
    """All actions of the packs named, refusing two actions of one name."""
    return actions_of([load_pack(r) for r in references])


def actions_of(packs: list[Pack]) -> tuple[ActionSpec, ...]:
    """The actions of ``packs``, refusing two actions of one name."""
    seen: dict[str, ActionSpec] = {}
    for pack in packs:
        for spec in pack.actions:
            if spec.name in seen:
                first = seen[spec.name].source
                raise InputError(spec.source, f"action '{spec.name}' is already defined at {first}")
            seen[spec.name] = spec
    return tuple(seen.values())
