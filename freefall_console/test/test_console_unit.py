"""The console's pure parts: which origins and hosts it obeys, and the vocabulary its page is built from (no
node, no server; the module imports rclpy, so these are not `unit` tests)."""

import pytest
from freefall_console.bridge import vocabulary
from freefall_console.server import allowed_hosts, origin_allowed

from freefall_common.faults import FAULTS
from freefall_common.flight import FIELD_NAMES
from freefall_common.gears import GEAR_IDS


@pytest.mark.parametrize(
    ("origin", "allowed"),
    [
        ("http://127.0.0.1:8080", True),
        ("http://localhost:8080", True),
        ("http://127.0.0.1:8081", False),  # another local page
        ("https://127.0.0.1:8080", False),
        ("http://evil.example", False),
        ("http://127.0.0.1:8080.evil.example", False),
        ("null", False),  # a sandboxed frame or a file:// page
        (None, False),  # no Origin at all: not a page of the console's
        ("", False),
    ],
)
def test_only_the_consoles_own_page_is_obeyed(origin, allowed):
    assert origin_allowed(origin, 8080) is allowed


def test_hosts_name_the_console_on_loopback_only():
    assert allowed_hosts(9000) == {"127.0.0.1:9000", "localhost:9000"}


def test_the_page_is_built_from_the_rigs_own_tables():
    v = vocabulary()
    assert [g["id"] for g in v["gears"]] == list(GEAR_IDS)
    assert [f["name"] for f in v["flight"]] == list(FIELD_NAMES)
    assert [f["code"] for f in v["faults"]] == [f.code for f in FAULTS]
    for fault, row in zip(FAULTS, v["faults"]):
        assert (row["magnitude"] is None) == (fault.magnitude is None)
