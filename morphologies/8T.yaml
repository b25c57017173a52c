# Morphology 8T (the foraging report's list). Bearings in degrees, counter-clockwise, 0 = straight ahead.
name: 8T
sensors:
  - type: typed
    bearing: 0
  - type: typed
    bearing: 45
  - type: typed
    bearing: 90
  - type: typed
    bearing: 135
  - type: typed
    bearing: 180
  - type: typed
    bearing: 225
  - type: typed
    bearing: 270
  - type: typed
    bearing: 315
  - type: target_area
  - type: pickup
