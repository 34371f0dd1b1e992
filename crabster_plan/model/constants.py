"""Constants used across the model, written once."""

from __future__ import annotations

import math

DEG = math.pi / 180.0  # [rad] per degree
G0 = 9.80665  # [m/s^2] standard gravity
GRAVITY = (0.0, 0.0, -G0)  # [m/s^2] gravity in the body frame of a level body (z up)
