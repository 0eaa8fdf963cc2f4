"""The lab around the rig, on the host computer's GPIO lines (libgpiod): lamp relay and
lamp-ready, door interlock and emergency stop, beacon; the lamp's warm-up watched
through the controller's reference detector (docs/hardware.md)."""
