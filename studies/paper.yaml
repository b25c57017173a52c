# The foraging report's study: 8 morphologies x 3 tasks x 10 seeds, paper preset,
# heterogeneous teams, individual selection. 240 runs; see `evoforage bench` for the time.
name: paper-morphology-study
morphologies: [1U, 1T, 3U, 3T, 8U, 8T, 4U3T, 4U4T]
tasks: [small, medium, large]
team_modes: [heterogeneous/individual]
seeds: 10
preset: paper
