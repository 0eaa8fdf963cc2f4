"""gonio_sim -- the rig simulator of the open goniophotometer.

It runs the real controller firmware (the SIL build of firmware/, loaded as a shared
library) in virtual time against a model of the rig, and presents the CAN bus to
python-can as the interface ``gonio_sim``::

    bus = can.Bus(interface="gonio_sim", channel="rig0", sample="aerogel", seed=3)

The host software reaches the simulator only through such a bus, exactly as it
reaches hardware.  See docs/simulator.md.
"""

__version__ = "0.1.0"

from .rig import Rig  # noqa: E402

__all__ = ["Rig", "__version__"]
