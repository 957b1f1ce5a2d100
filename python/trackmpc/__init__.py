"""trackmpc: tracking MPC and multicopter trajectory generation.

The numerical core is C++ (module ``trackmpc._trackmpc``); everything it exports is
re-exported here. Library errors arrive as ``trackmpc.Error`` and its subclasses.
"""
from ._trackmpc import *  # noqa: F401,F403
from ._trackmpc import __version__  # noqa: F401
