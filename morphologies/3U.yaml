# Morphology 3U (the foraging report's list). Bearings in degrees, counter-clockwise, 0 = straight ahead.
name: 3U
sensors:
  - type: ultrasonic
    bearing: 0
  - type: ultrasonic
    bearing: 90
  - type: ultrasonic
    bearing: 270
  - type: target_area
  - type: pickup
