# Morphology 1U (the foraging report's list). Bearings in degrees, counter-clockwise, 0 = straight ahead.
name: 1U
sensors:
  - type: ultrasonic
    bearing: 0
  - type: target_area
  - type: pickup
