# The foraging report's study at a stated fraction of its budget, sized for about 2 hours on
# 2 cores: all 8 morphologies, the medium and large tasks, 5 seeds, 20 robots and the tasks'
# full 10 000 steps, as the report; population 200 x 30 generations, 1 shuffle x 2 episodes
# (the report: 700 x 70, 3 x 3).
# Evaluations: 80 runs x 30 generations x 10 teams x 2 episodes = 48 000, against the full
# study's 240 x 70 x 35 x 9 = 5 292 000: 0.91 % of its budget (2.7 % per run).
# Resumable: `evoforage sweep studies/reduced.yaml` continues where a killed sweep stopped.
name: reduced-morphology-study
morphologies: [1U, 1T, 3U, 3T, 8U, 8T, 4U3T, 4U4T]
tasks: [medium, large]
team_modes: [heterogeneous/individual]
seeds: 5
preset: paper
gp: {population: 200, generations: 30}
teams: {shuffles: 1, episodes: 2}
