# The medium task scaled up 16x in area and resources: 80 x 80 m, 80 of each size.
# `evoforage bench --task experiments/medium-80m-task.yaml --robots 320 --steps 2000`
# measures 320 robots at the density of 20 in the 20 m arena (README, Performance: Scaling).
arena_size: [80.0, 80.0]
resources: {small: 80, medium: 80, large: 80}
