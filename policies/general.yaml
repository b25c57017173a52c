kind: bounty-policy
name: evolved-run1
trees:
- div(mul(div(mul(P, add(GROW, N)), DC), add(GROW, add(GROW, add(GROW, N)))), add(B, mul(min(0.5, P), add(B, mul(min(0.5, P), add(B, R))))))
max_depth: 7
formula:
- P * (GROW + N) / DC * (GROW + GROW + GROW + N) / (B + min(0.5, P) * (B + min(0.5, P) * (B + R)))
provenance:
  run_id: 1
  db: runs/general.db
  generation: 16
  index: 32
  fitness: 0.8718826135854469
  seed: 1
  config:
    direction: min
    executor:
      connect_timeout: 10.0
      kind: process
      scheduler: null
      workers: null
    experiments:
    - static
    - dynamic-agents
    - dynamic-tasks
    - unreliable
    gp:
      crossover: 0.9
      elitism: 0.25
      generations: 20
      init_max_depth: 5
      init_min_depth: 2
      max_depth: 7
      mutation: 0.1
      mutation_depth: 4
      population: 40
      tournament_size: 7
    inputs: all
    normalise: simple
    policies: shared
    preset: general
    problem: bounty
    seed: 1
    seeds: 2
    steps: 100000
