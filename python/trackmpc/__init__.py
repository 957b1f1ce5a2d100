"""trackmpc: tracking MPC and multicopter trajectory generation.

The numerical core is C++ (module ``trackmpc._trackmpc``); everything it exports is
re-exported here. Library errors arrive as ``trackmpc.Error`` and its subclasses.

Closed loops: every controller (``TrackingMpc``, ``MpcForTracking``, ``TargetLqr``,
``RedesignedTrackingMpc``) is a ``Controller``; ``ClosedLoop(plant, controller, reference,
ClosedLoopSettings(steps=...), estimator=None)`` drives one on a ``LtiPlant`` / ``CstrPlant``
tracking a ``Reference`` and records a ``Trace``.
"""
from ._trackmpc import *  # noqa: F401,F403
from ._trackmpc import __version__  # noqa: F401
