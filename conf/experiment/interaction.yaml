# E1 Interaction (brief §7): 3 ratios x 4 methods (+ 1 ablation) x `trials` seeds, no obstacles,
# random aliens.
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
  method: [gut_nc, qmix_pc, gut_pc, gut_fc, gut_fc_brief]   # gut_fc_brief: the ablation of
  # the fitted game (the GUT methods play explore_fitted), GUT (FC) on the brief's coefficients
path: [scenario, method, seed]
# The table `gutlab tables` writes from the rows (schema: gutlab/tables.py).
tables:
  - file: interaction_win_rate
    title: "E1 interaction: winning rate"
    rows:
      key: scenario
      header: ratio
      values: {explore_20v30: 20e vs 30a, explore_25v25: 25e vs 25a, explore_30v20: 30e vs 20a}
    columns:
      key: method
      field: column
      values: {gut_nc: GUT (NC), qmix_pc: QMIX (PC), gut_pc: GUT (PC), gut_fc: GUT (FC),
               gut_fc_brief: "GUT (FC), brief"}
    where: {information: complete}
    assume: {information: complete}   # a row without information counts as complete
    metrics:
      - name: wr
        label: win rate
        aggregate: rate
        interval: wilson
        digits: 2
        show_n: always
      - {name: stalemate, label: stalemates, aggregate: rate, keys: [outcome],
         equals: stalemate, interval: none, digits: 2, hidden: true}
    notes:
      - "win rate over trials (a timeout or a stalemate is not a win) [Wilson 95 % interval]
        (n trials)"
    csv: [ratio, scenario, method, column, trials, n, wins, timeouts, stalemate, wr, wr_lo,
          wr_hi]
  - file: interaction_decision_mix
    title: "E1 interaction: what the methods did"
    rows:
      key: scenario
      header: ratio
      values: {explore_20v30: 20e vs 30a, explore_25v25: 25e vs 25a, explore_30v20: 30e vs 20a}
    columns:
      key: method
      field: column
      values: {gut_nc: GUT (NC), qmix_pc: QMIX (PC), gut_pc: GUT (PC), gut_fc: GUT (FC),
               gut_fc_brief: "GUT (FC), brief"}
    where: {information: complete}
    assume: {information: complete}
    outer: columns
    metrics:
      - {name: attack, label: attack share, keys: [attack_share], aggregate: mean,
         interval: none, digits: 2}
      - {name: groups, label: groups per decision, keys: [mean_groups], aggregate: mean,
         interval: none, digits: 2}
      - {name: deciders, label: deciding groups, keys: [mean_deciding_groups], aggregate: mean,
         interval: none, digits: 2}
      - {name: stalemate, label: stalemates, aggregate: rate, keys: [outcome],
         equals: stalemate, interval: none, digits: 2}
    notes:
      - "What the methods did (issue 11): attack share = the share of a round's decisions on
        perceived aliens that attack, groups per decision = the sub-groups they ask for,
        deciding groups = the explorer groups deciding per step, each a mean over trials;
        stalemates = the share of trials that ended with nothing moving"
# The figure `gutlab figures` draws from the same cells: results/interaction_costs.png.
figures:
  - file: interaction_costs
    title: "E1 interaction (mean over trials, 95 % bootstrap CI)"
    groups:
      key: scenario
      values: {explore_20v30: 20e vs 30a, explore_25v25: 25e vs 25a, explore_30v20: 30e vs 20a}
    bars:
      key: method
      values: {gut_nc: GUT (NC), qmix_pc: QMIX (PC), gut_pc: GUT (PC), gut_fc: GUT (FC),
               gut_fc_brief: "GUT (FC), brief"}
    where: {information: complete}
    panels:
      - {label: explorer average HP cost, keys: [explorer_avg_hp_cost], undefined: no explorers}
      - {label: explorers lost per alien killed, keys: [explorers_lost_per_alien_killed],
         undefined: no alien killed}
      - {label: HP cost per alien killed, keys: [hp_cost_per_alien_killed],
         undefined: no alien killed}
