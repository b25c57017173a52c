# The demo's world with a single (to-food) pheromone: ants carrying food find the nest by
# the demo's random walk (momentum, else a random free neighbour).
name: one-pheromone
pheromones: one
