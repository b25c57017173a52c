# Morphology 4U4T (the foraging report's list). Bearings in degrees, counter-clockwise, 0 = straight ahead.
name: 4U4T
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
    bearing: 45
  - type: typed
    bearing: 135
  - type: typed
    bearing: 225
  - type: typed
    bearing: 315
  - type: target_area
  - type: pickup
