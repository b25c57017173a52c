# The Quickstart's quick run, with knocked-out credit taken back from the collectors
# (fitness.knockout_debits: collectors) instead of from the robots that knocked it out.
#   evoforage evolve --config experiments/quick-collectors.yaml
morphology: 3U
preset: quick
task:
  name: small-collectors
  resources: {small: 15}
  fitness: {knockout_debits: collectors}
