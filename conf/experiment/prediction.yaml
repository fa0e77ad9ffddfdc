# E2 Information prediction (brief §7): 5 ratios without obstacles plus the obstacle scenario
# (aliens Greedy/QMIX there), x 3 information models x `trials` seeds; explorers use GUT (FC).
#   gutlab run -m experiment=prediction [trials=3]
# `gutlab tables` turns the rows into results/system_utility.*
name: prediction
trials: 10
axes:
  scenario: [explore_20v30, explore_20v25, explore_25v25, explore_25v20, explore_30v20,
             explore_obstacles]
  scenario.information: [complete, linear, polynomial]
  method: [gut_fc]
path: [scenario, scenario.information, seed]
