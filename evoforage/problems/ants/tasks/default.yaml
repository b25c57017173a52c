# MASON's antsforage demo (Panait & Luke 2004): every value here is the default.
name: default
width: 100
height: 100
nest: [75, 75]
food: [25, 25]
obstacles: two          # two | none | one | one-long
ants: 1000
steps: 10000
evaporation: 0.999
reward: 1.0
cut_down: 0.9
diagonal_cut_down: null # null: cut_down ** sqrt(2)
momentum: 0.8
random_action: 0.1
pheromones: two         # two | one (to-food only; the nest found by random walk)
