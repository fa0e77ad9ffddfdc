# @package _global_
# E1 Interaction (brief §7): 3 ratios x 4 methods x `trials` seeds, no obstacles, random aliens.
#   gutlab run -m experiment=interaction            (10 trials, the paper's count)
#   gutlab run -m experiment=interaction trials=3   (a quick look)
# Rows land in results/runs/interaction/<scenario>/<method>/seed<k>/result.json; a re-run skips
# the jobs whose row exists. `gutlab tables` turns them into results/interaction_win_rate.*
defaults:
  - override /hydra/sweeper: gutlab   # checks one job per configuration, not one per seed

experiment_name: interaction
trials: 10

hydra:
  sweep:
    dir: results/runs/interaction
    subdir: ${hydra:runtime.choices.scenario}/${hydra:runtime.choices.method}/seed${seed}
  sweeper:
    params:
      seed: range(0,${trials})   # outermost: long and short episodes interleave, so workers stay busy
      scenario: explore_20v30,explore_25v25,explore_30v20
      method: gut_nc,qmix_pc,gut_pc,gut_fc
