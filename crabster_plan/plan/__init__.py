"""Point-to-point plans of one leg (kind: plan): problem, transcription, verification, export; run is the only module
that draws.
"""
