"""Input and output at the edges: the YAML node reader, atomic files, text tables, figure helpers and every exit-code
error. Imports nothing else of crabster_plan.
"""
