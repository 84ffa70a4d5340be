"""freefall_monitor: extension checks (pure functions), cockpit indication and rosbag2 recording."""
