"""freefall_sim: the landing-gear free-fall model (``freefall_sim.model``, no ROS) and its ROS 2 node."""
