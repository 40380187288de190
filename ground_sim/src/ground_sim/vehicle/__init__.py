"""Chaser and target models: vehicle config, rigid body, thrusters, sensors, truth (SI units)."""
