"""Periodic swimming strokes (kind: stroke): problem, transcription, evaluation and verification, export; run draws."""
