"""Action packs: directories of YAML specs, built in (``inchworm/actions``) or the user's own."""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from inchworm.dsl.source import load_yaml, mapping, sequence
from inchworm.dsl.spec import ActionSpec, parse_spec
from inchworm.errors import InputError, Position

DEFAULT_PACKS = ("paper",)


@dataclass(frozen=True)
class Pack:
    name: str
    path: Path
    actions: tuple[ActionSpec, ...]


def builtin_packs() -> list[str]:
    root = resources.files("inchworm.actions")
    return sorted(p.name for p in root.iterdir() if p.is_dir() and not p.name.startswith("_"))


def _resolve(reference: str) -> Path:
    path = Path(reference)
    if path.exists():
        return path
    if reference in builtin_packs():
        return Path(str(resources.files("inchworm.actions").joinpath(reference)))
    known = ", ".join(builtin_packs())
    raise InputError(Position(reference, 1, 1), f"no such action pack (built in: {known}; or give a directory)")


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
    """A pack from a built-in name, a directory of YAML files, or one YAML file.

    A file holds one action, or a list of them under ``actions:``.
    """
    path = _resolve(reference)
    specs: list[ActionSpec] = []
    for file in _files(path):
        root = load_yaml(file)
        if isinstance(root.value, dict) and "actions" in root.value:
            items = mapping(root, required=("actions",), what="an action file")
            specs.extend(parse_spec(n) for n in sequence(items["actions"], "actions"))
        else:
            specs.append(parse_spec(root))
    return Pack(path.name if path.is_dir() else path.stem, path, tuple(specs))


def load_actions(references: tuple[str, ...] | list[str] = DEFAULT_PACKS) -> tuple[ActionSpec, ...]:
    """All actions of the packs named, refusing two actions of one name."""
    seen: dict[str, ActionSpec] = {}
    for reference in references:
        for spec in load_pack(reference).actions:
            if spec.name in seen:
                first = seen[spec.name].source
                raise InputError(spec.source, f"action '{spec.name}' is already defined at {first}")
            seen[spec.name] = spec
    return tuple(seen.values())
