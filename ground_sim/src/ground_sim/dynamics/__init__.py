"""Earth–Moon ER3BP dynamics in normalised units (DU, TU): primaries, absolute motion in M,
LVLH kinematics, relative models and the NRHO. SI conversion factors in ``constants``."""
