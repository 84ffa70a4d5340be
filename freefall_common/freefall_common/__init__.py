"""The freefall rig's vocabulary as data: the one place each of its words is defined.

- :mod:`freefall_common.gears`: the gears (ids, order, swing geometry, default limits) and their phases.
- :mod:`freefall_common.faults`: the fault table (code, name, what it acts on, magnitude and its range).
- :mod:`freefall_common.flight`: the flight condition, its fields with units, ranges and command-line flags.
- :mod:`freefall_common.limits`: the monitor's acceptance limits per gear.
- :mod:`freefall_common.cockpit`: the gear lights and the cockpit messages.
- :mod:`freefall_common.outcomes`: how an extension ended (reports) and what the sim is doing (heartbeat).
- :mod:`freefall_common.names`: node, topic and service names, message types, stepping modes.
- :mod:`freefall_common.yamlfile`: strict reading of the rig's YAML files (UTF-8, no duplicate keys).
- :mod:`freefall_common.summary`: the per-gear result object of ``freefall simulate``, ``replay`` and ``rig``.
- :mod:`freefall_common.threads` and :mod:`freefall_common.processes`: the rig's threads named at the OS level,
  and child processes that end with the process that started them.
- :mod:`freefall_common.ros`: the nodes' shared rclpy helpers; :mod:`freefall_common.reader`: subscriptions
  served off rclpy's executor (the only two modules here that import ROS).

The message constants (phases, lights, fault codes) are the ``.msg`` files' own; a test checks the tables here
against them.
"""
