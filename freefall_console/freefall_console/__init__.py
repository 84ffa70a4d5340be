"""The freefall rig's operator console."""
