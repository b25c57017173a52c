# A small version of the foraging report's study (README, `evoforage sweep`, gives its time):
# 8 morphologies x 3 tasks x 2 seeds, 60 individuals x 10 generations, 10 robots, 1200 steps.
name: small-morphology-study
morphologies: [1U, 1T, 3U, 3T, 8U, 8T, 4U3T, 4U4T]
tasks: [small, medium, large]
team_modes: [heterogeneous/individual]
seeds: 2
preset: quick
gp: {population: 60, generations: 10}
teams: {shuffles: 1, episodes: 2}
robots: 10
steps: 1200
