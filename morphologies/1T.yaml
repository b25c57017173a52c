# Morphology 1T (the foraging report's list). Bearings in degrees, counter-clockwise, 0 = straight ahead.
name: 1T
sensors:
  - type: typed
    bearing: 0
  - type: target_area
  - type: pickup
