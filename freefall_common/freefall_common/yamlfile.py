"""Reading the rig's YAML files (parameters, scenarios, studies) strictly: UTF-8 text, valid YAML, no key given
twice in a mapping. Every refusal names the file (and the line); no ROS import."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml


class YamlFileError(ValueError):
    """A YAML file that cannot be used; the message names the file, and the line where there is one."""


# libyaml's parser where PyYAML has it (the pure-Python one took 60 ms of every node start for the nominal set).
_SAFE_LOADER: type[yaml.SafeLoader] = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class StrictLoader(_SAFE_LOADER):  # type: ignore[valid-type,misc]  # chosen at import
    """yaml's safe loader, refusing a mapping that gives a key twice (yaml keeps the last one silently)."""

    origin = "<yaml>"

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: dict[object, int] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            line = key_node.start_mark.line + 1
            if isinstance(key, (str, int, float, bool)) and key in seen:
                raise YamlFileError(
                    f"{self.origin}: line {line}: '{key}' is given twice in one mapping (first on line {seen[key]})"
                )
            seen[key] = line
        return super().construct_mapping(node, deep=deep)


# PyYAML reads YAML 1.1, where a number with an exponent is a float only with a dot and a signed exponent
# (0.55e-3): 5e-4, 1e9 and 1.0e9 were text, and a scenario's ``at: 1e3`` was refused as "not a number". The rig's
# files read them as YAML 1.2 does, as floats (quoted, they stay text).
StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def read_text(path: Path) -> str:
    """The file's text (UTF-8), or YamlFileError saying why it cannot be read."""
    if path.is_dir():
        raise YamlFileError(f"{path}: is a directory, not a file")
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise YamlFileError(f"{path}: cannot read ({err.strerror})") from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        raise YamlFileError(f"{path}: line {line}: not UTF-8 text (byte 0x{raw[err.start]:02x})") from None


def load(path: str | Path, loader: type[StrictLoader] = StrictLoader) -> Any:
    """The YAML document in ``path`` (refusing duplicate keys); YamlFileError naming the file and line."""
    path = Path(path)
    text = read_text(path)
    bound = type(loader.__name__, (loader,), {"origin": str(path)})
    try:
        return yaml.load(text, Loader=bound)  # a SafeLoader subclass: no arbitrary objects
    except yaml.YAMLError as err:
        raise YamlFileError(f"{path}: not valid YAML ({err})".replace("\n", " ")) from None
