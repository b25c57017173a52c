# Morphology 3T (the foraging report's list). Bearings in degrees, counter-clockwise, 0 = straight ahead.
name: 3T
sensors:
  - type: typed
    bearing: 0
  - type: typed
    bearing: 90
  - type: typed
    bearing: 270
  - type: target_area
  - type: pickup
