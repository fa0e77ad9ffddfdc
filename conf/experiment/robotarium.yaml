# @package _global_
# Robotarium (brief §8): 3 scenarios x 3 methods (Random, Greedy, GUT) x `trials` seeds on the
# profile faithful to the official simulator. Each scenario picks its own GUT game.
#   gutlab run -m experiment=robotarium [trials=3]
# `gutlab tables` turns the rows into results/robotarium.*
defaults:
  - override /hydra/sweeper: gutlab   # checks one job per configuration, not one per seed

experiment_name: robotarium
trials: 10

hydra:
  sweep:
    dir: results/runs/robotarium
    subdir: ${hydra:runtime.choices.scenario}/${hydra:runtime.choices.method}/seed${seed}
  sweeper:
    params:
      seed: range(0,${trials})   # outermost: long and short episodes interleave, so workers stay busy
      scenario: robotarium_1v1,robotarium_1v2,robotarium_4v3
      method: random,greedy,gut
