# A forager that waits for helpers: it stops short of a resource until it sees another robot
# close by (a helper for a medium or large resource, which need 2 and 3 robots) or has
# waited 60 steps, then grabs. No shipped sensor reports a resource's size, so it waits at
# every resource. Needs a typed sensor.
name: forager_wait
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
      - if CanSee(resource) and DistanceTo(resource) < 0.5: wait
      - if Done: search
  wait:
    behaviour: Stop
    transitions:
      - if Attached: release
      - if CanSee(robot) and DistanceTo(robot) < 1.0: grab
      - if TimeInState >= 60: grab
      - if not CanSee(resource) and not CanSee(robot): search
  grab:
    behaviour: Grab
    transitions:
      - if Attached: release
      - if TimeInState >= 20: search
  release:
    behaviour: Release
    transitions:
      - if TimeInState >= 15: search
