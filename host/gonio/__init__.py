"""gonio -- host software of the open goniophotometer.

It reaches the rig only through a python-can bus (hardware or the simulator's
``gonio_sim`` interface alike) and the python ``canopen`` package; see DESIGN.md 4a.
"""

__version__ = "0.1.0"
