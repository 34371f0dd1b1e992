"""Posture studies: the paper's SCARA, a leg's drag-optimal postures, the whole robot's stance in a current."""
