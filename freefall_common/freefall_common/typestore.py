"""The rig's message types for rosbags (no rclpy import): the stock ROS 2 Jazzy typestore with the installed
``freefall_interfaces`` definitions registered, the one definition of them. The monitor decodes the states with
decoders generated from it (``freefall_monitor.decoding``) and writes its bags with it; the sim encodes its
states with it (both faster than rclpy's message classes)."""

from __future__ import annotations

import functools
from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

INTERFACES_PACKAGE = "freefall_interfaces"


def interfaces_share_dir() -> Path:
    """Share directory of the installed ``freefall_interfaces`` (holds ``msg/*.msg`` and ``srv/*.srv``)."""
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory(INTERFACES_PACKAGE))


def interface_definitions() -> dict[str, str]:
    """Message definitions by ROS type name, from the installed files.

    Services give two entries, ``<pkg>/srv/<Name>_Request`` and ``..._Response`` (the halves of the .srv).
    """
    share = interfaces_share_dir()
    definitions = {f"{INTERFACES_PACKAGE}/msg/{f.stem}": f.read_text() for f in sorted(share.glob("msg/*.msg"))}
    for srv_file in sorted(share.glob("srv/*.srv")):
        request, response = srv_file.read_text().split("\n---\n")
        definitions[f"{INTERFACES_PACKAGE}/srv/{srv_file.stem}_Request"] = request
        definitions[f"{INTERFACES_PACKAGE}/srv/{srv_file.stem}_Response"] = response
    return definitions


@functools.lru_cache(maxsize=1)
def rig_typestore() -> Typestore:
    """ROS 2 Jazzy typestore with every ``freefall_interfaces`` message and service half registered."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types: dict = {}
    for name, text in interface_definitions().items():
        for parsed_name, definition in get_types_from_msg(text, name).items():
            # rosbags files a non-msg name under .../srv/msg/...; keep the ROS name.
            types[parsed_name.replace("/srv/msg/", "/srv/")] = definition
    store.register(types)  # all at once: RigState depends on GearState, HydraulicState, ...
    return store
