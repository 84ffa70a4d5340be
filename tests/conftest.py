"""Test configuration: the rig's launch-free fixtures (ros_domain, node_process, in_process)."""

import os

import pytest

if "FREEFALL_ROOT" not in os.environ:
    pytest.exit("run the tests inside the rig's environment: scripts/freefall test", returncode=2)

pytest_plugins = ["freefall_rig.pytest_plugin", "pytester"]
