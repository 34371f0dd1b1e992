"""Optimal-control machinery shared by every problem kind: collocation schemes, the NLP core, IPOPT options, shared
YAML blocks. Imports io and model.
"""
