# Morphology 4U3T (the foraging report's list). Bearings in degrees, counter-clockwise, 0 = straight ahead.
name: 4U3T
sensors:
  - type: ultrasonic
    bearing: 0
  - type: ultrasonic
    bearing: 90
  - type: ultrasonic
    bearing: 180
  - type: ultrasonic
    bearing: 270
  - type: typed
    bearing: 0
  - type: typed
    bearing: 90
  - type: typed
    bearing: 270
  - type: target_area
  - type: pickup
