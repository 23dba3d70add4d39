"""The Mission: what the vehicle flies, its camera and gimbal items, the flight-time estimate and item count."""

from .core import Mission as Mission
from .core import from_plan as from_plan
