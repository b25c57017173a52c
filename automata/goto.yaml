# GoTo(X): face X and drive at it, built from Forward and the rotations (HiTAB's GoTo(A)).
# Done when X is out of sight for a while.
name: goto
parameters: [X]
start: ahead
states:
  ahead:
    behaviour: Forward
    transitions:
      - if CanSee(X) and DirectionTo(X) > 0.1: left
      - if CanSee(X) and DirectionTo(X) < -0.1: right
      - if not CanSee(X) and TimeInState >= 5: done
  left:
    behaviour: RotateLeft(0.5)
    transitions:
      - if CanSee(X) and DirectionTo(X) > -0.1 and DirectionTo(X) < 0.1: ahead
      - if TimeInState >= 12: done
  right:
    behaviour: RotateRight(0.5)
    transitions:
      - if CanSee(X) and DirectionTo(X) > -0.1 and DirectionTo(X) < 0.1: ahead
      - if TimeInState >= 12: done
  done:
    behaviour: Done
