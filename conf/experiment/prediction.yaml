# @package _global_
# E2 Information prediction (brief §7): 5 ratios without obstacles plus the obstacle scenario
# (aliens Greedy/QMIX there), x 3 information models x `trials` seeds; explorers use GUT (FC).
#   gutlab run -m experiment=prediction [trials=3]
# `gutlab tables` turns the rows into results/system_utility.*
defaults:
  - override /hydra/sweeper: gutlab   # checks one job per configuration, not one per seed

experiment_name: prediction
trials: 10

hydra:
  sweep:
    dir: results/runs/prediction
    subdir: ${hydra:runtime.choices.scenario}/${scenario.information}/seed${seed}
  sweeper:
    params:
      seed: range(0,${trials})   # outermost: long and short episodes interleave, so workers stay busy
      scenario: explore_20v30,explore_20v25,explore_25v25,explore_25v20,explore_30v20,explore_obstacles
      scenario.information: complete,linear,polynomial
      method: gut_fc
