# The hand-written forager: Wander -> GoTo(resource) -> Grab -> (the pickup heuristic
# carries the load into the target area) -> Release -> Wander. It leaves alone resources
# seen from inside the target area (collected ones: pushing them knocks them out). Needs a
# typed sensor.
name: forager
start: search
states:
  search:
    automaton: wander
    transitions:
      - if CanSee(resource) and not InTargetArea: approach
  approach:
    automaton: goto(resource)
    transitions:
      - if Attached: release
      - if InTargetArea: search
      - if CanSee(resource) and DistanceTo(resource) < 0.3: grab
      - if Done: search
  grab:
    behaviour: Grab
    transitions:
      - if Attached: release
      - if TimeInState >= 20: search
  release:
    behaviour: Release
    transitions:
      - if TimeInState >= 15: search
