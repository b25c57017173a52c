# Morphology 8U (the foraging report's list). Bearings in degrees, counter-clockwise, 0 = straight ahead.
name: 8U
sensors:
  - type: ultrasonic
    bearing: 0
  - type: ultrasonic
    bearing: 45
  - type: ultrasonic
    bearing: 90
  - type: ultrasonic
    bearing: 135
  - type: ultrasonic
    bearing: 180
  - type: ultrasonic
    bearing: 225
  - type: ultrasonic
    bearing: 270
  - type: ultrasonic
    bearing: 315
  - type: target_area
  - type: pickup
