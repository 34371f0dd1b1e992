"""Trajectories and what is done with them: TOPP-RA retiming, simulation, model outputs along a motion. Imports io and
model.
"""
