# Morphology 1T (SPEC §A). Bearings in degrees, counter-clockwise, 0 = straight ahead.
name: 1T
sensors:
  - type: typed
    bearing: 0
  - type: target_area
  - type: pickup
