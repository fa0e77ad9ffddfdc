# E1 Interaction (brief §7): 3 ratios x 4 methods x `trials` seeds, no obstacles, random aliens.
#   gutlab run -m experiment=interaction            (10 trials, the paper's count)
#   gutlab run -m experiment=interaction trials=3   (a quick look)
# Rows land in results/runs/interaction/<scenario>/<method>/seed<k>/result.json; a re-run skips
# the jobs whose row exists. `gutlab tables` turns them into results/interaction_win_rate.*
# An experiment file is data like any config file: gutlab's sweeper turns `axes` into Hydra's
# sweep (seeds 0 .. trials-1 outermost, so long and short episodes interleave) and `path` into
# each job's row folder below results/runs/<name>/.
name: interaction
trials: 10
axes:
  scenario: [explore_20v30, explore_25v25, explore_30v20]
  method: [gut_nc, qmix_pc, gut_pc, gut_fc]
path: [scenario, method, seed]
