# A forager for ultrasonic-only robots (3U, 8U): they see objects but not what they are, so
# it heads for the nearest object of any kind and lets the pickup sensor tell a resource
# (a touched resource attaches). Wander -> GoTo(object) -> Grab -> Release -> Wander; it
# gives up on an object that did not attach (a wall, a robot) after a while.
name: forager_u
start: search
states:
  search:
    automaton: wander
    transitions:
      - if CanSee(object) and not InTargetArea and TimeInState >= 10: approach
  approach:
    automaton: goto(object)
    transitions:
      - if Attached: release
      - if InTargetArea: search
      - if CanSee(object) and DistanceTo(object) < 0.3: grab
      - if Done: search
      - if TimeInState >= 80: search
  grab:
    behaviour: Grab
    transitions:
      - if Attached: release
      - if TimeInState >= 20: search
  release:
    behaviour: Release
    transitions:
      - if TimeInState >= 15: search
