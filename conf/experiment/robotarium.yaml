# Robotarium (brief §8): 3 scenarios x 3 methods (Random, Greedy, GUT) x `trials` seeds on the
# profile faithful to the official simulator. Each scenario picks its own GUT game.
#   gutlab run -m experiment=robotarium [trials=3]
# `gutlab tables` turns the rows into results/robotarium.*
name: robotarium
trials: 10
axes:
  scenario: [robotarium_1v1, robotarium_1v2, robotarium_4v3]
  method: [random, greedy, gut]
path: [scenario, method, seed]
