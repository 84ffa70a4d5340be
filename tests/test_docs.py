"""The generated documentation stays a true view of its sources."""

import importlib.util
import os
import re
import subprocess
from pathlib import Path

import pytest

pytestmark = pytest.mark.unit

ROOT = Path(os.environ["FREEFALL_ROOT"])


def test_parameter_table_matches_the_yaml():
    spec = importlib.util.spec_from_file_location("parameter_table", ROOT / "docs" / "parameter_table.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    committed = (ROOT / "docs" / "parameters.md").read_text()
    assert committed == module.render(), "docs/parameters.md is stale: run docs/parameter_table.py"


def tracked_files() -> list[Path]:
    listed = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    return [ROOT / name for name in listed.decode().split("\0") if name]


OUTSIDE = ("../" + "shared", "shared " + "notes")  # the project's working folder beside the clone (spelt so here)


def test_nothing_in_the_repository_points_outside_it():
    outside = []
    for path in tracked_files():
        if path.suffix in {".png", ".mcap", ".db3"} or not path.is_file():
            continue
        text = path.read_text(errors="replace")
        if any(word in text for word in OUTSIDE):
            outside.append(str(path.relative_to(ROOT)))
    assert outside == []


def test_every_relative_link_of_the_docs_names_a_file_of_the_repository():
    broken = []
    for doc in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", doc.read_text()):
            if "://" not in target and not (doc.parent / target).resolve().is_relative_to(ROOT):
                broken.append(f"{doc.name}: {target} (outside the repository)")
            elif "://" not in target and not (doc.parent / target).exists():
                broken.append(f"{doc.name}: {target}")
    assert broken == []


def field_exists(msgtype: str, path: str) -> bool:
    """Whether ``path`` (``gears[0].kinetic_energy``) names a field of the ROS message type ``msgtype``."""
    import importlib

    def get_message(kind: str) -> type:
        package, _, name = kind.partition("/msg/")
        return getattr(importlib.import_module(f"{package}.msg"), name)

    kind: str | None = msgtype
    for part in filter(None, path.split(".")):
        if kind is None:
            return False  # a primitive has no fields
        name = part.split("[", 1)[0]
        fields = get_message(kind).get_fields_and_field_types()
        if name not in fields:
            return False
        element = fields[name].removeprefix("sequence<").split(",")[0].rstrip(">")
        package, _, type_name = element.partition("/")
        kind = f"{package}/msg/{type_name}" if type_name else None
    return True


def test_viewer_configs_name_the_rigs_topics_and_fields():
    import json

    import yaml

    from freefall_common import names

    layout = json.loads((ROOT / "docs/viewers/freefall.foxglove.json").read_text())
    types = {names.absolute(topic): kind for topic, kind in names.TOPIC_TYPES.items()}
    panels = layout["configById"].values()
    paths = [p["value"] for panel in panels for p in panel.get("paths", [])]
    paths += [panel["topicPath"] for panel in panels if "topicPath" in panel]
    paths += [topic for panel in panels for topic in panel.get("topics", {})]
    assert len(paths) >= 8
    for path in paths:
        topic, _, fields = path.partition(".")
        assert topic in types, path
        assert field_exists(types[topic], fields), path
    assert not field_exists(types["/freefall/state"], "gears[0].no_such_field")  # the check can fail
    rviz = yaml.safe_load((ROOT / "docs/viewers/freefall.rviz").read_text())
    displays = rviz["Visualization Manager"]["Displays"]
    assert any(d.get("Topic", {}).get("Value") == names.absolute(names.MARKERS) for d in displays)
    assert rviz["Visualization Manager"]["Global Options"]["Fixed Frame"] == "aircraft"
