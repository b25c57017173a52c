# A small world for quick checks and the CI smoke evolution: 30 x 30 cells, no obstacles,
# 100 ants; every other value is the demo's.
name: small
width: 30
height: 30
nest: [20, 20]
food: [8, 8]
obstacles: none
ants: 100
steps: 1000
