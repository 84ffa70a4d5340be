"""freefall_rig: run the freefall rig without a launch system (domains, node processes, Rig API)."""
