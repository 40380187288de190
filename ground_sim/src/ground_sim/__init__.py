"""ground_sim: the ground side of the HERACLES/Gateway rendezvous bench.

ER3BP truth dynamics, the chaser and target models, sensors and thrusters,
the HIL and SIL drivers that talk to the flight code, offline table
generators and run reports. SI units at every public interface.
"""

__version__ = "0.1.0"
