"""The rig's command line (``scripts/freefall``): a thin layer over the model, the nodes and the rig API."""
