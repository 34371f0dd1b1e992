"""Walking gaits on the seabed in a current (``kind: gait``): problem, transcription, verification, export."""
