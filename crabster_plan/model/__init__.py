"""The physics: robot description, environment, kinematics, hydrodynamics, inertia, dynamics, actuators, body,
compiled-function cache. Imports only io.
"""
