# Wander: drift about, turning away from whatever is close ahead. Any morphology with a
# proximity sensor (ultrasonic or typed) can run it.
name: wander
start: drift
states:
  drift:
    behaviour: Wander
    transitions:
      - if DistanceTo(object) < 0.5 and DirectionTo(object) >= 0: turn_right
      - if DistanceTo(object) < 0.5: turn_left
  turn_left:
    behaviour: RotateLeft
    transitions:
      - if TimeInState >= 4: drift
  turn_right:
    behaviour: RotateRight
    transitions:
      - if TimeInState >= 4: drift
