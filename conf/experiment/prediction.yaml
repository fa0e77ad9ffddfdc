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
# The table `gutlab tables` writes from the rows (schema: gutlab/tables.py).
tables:
  - file: system_utility
    title: "E2 information prediction: system utility"
    rows:
      key: scenario
      header: ratio
      blocks:
        - label: without obstacles
          values: {explore_20v30: "20:30", explore_20v25: "20:25", explore_25v25: "25:25",
                   explore_25v20: "25:20", explore_30v20: "30:20"}
        - label: with obstacles
          values: {explore_obstacles: "25:25"}
    columns:
      key: information
      values: {complete: complete, linear: linear, polynomial: polynomial}
    where: {method: gut_fc}
    outer: columns
    metrics:
      - {name: wr, label: WR, aggregate: rate, interval: wilson, digits: 2, show_n: when_short}
      - {name: c_se_w, label: C_se/w, latex: "$C_{se}/w$", keys: [system_energy_cost, energy_cost],
         aggregate: mean, per_win: true, interval: bootstrap, digits: 1}
      - {name: c_shp_w, label: C_shp/w, latex: "$C_{shp}/w$", keys: [system_hp_cost, hp_cost],
         aggregate: mean, per_win: true, interval: bootstrap, digits: 1}
    notes:
      - "WR: win rate [Wilson 95 %]; C_se/w, C_shp/w: system energy / HP cost (summed over
        explorers) averaged over all trials, divided by WR [percentile bootstrap 95 % over
        trials, {resamples} resamples, seed {seed}; ∞ = some resamples have no win]; — = no win"
      - "(n=k) marks a cell with fewer trials than asked for"
  - file: prediction_decision_mix
    title: "E2 information prediction: what GUT (FC) did"
    rows:
      key: scenario
      header: ratio
      blocks:
        - label: without obstacles
          values: {explore_20v30: "20:30", explore_20v25: "20:25", explore_25v25: "25:25",
                   explore_25v20: "25:20", explore_30v20: "30:20"}
        - label: with obstacles
          values: {explore_obstacles: "25:25"}
    columns:
      key: information
      values: {complete: complete, linear: linear, polynomial: polynomial}
    where: {method: gut_fc}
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
# The figure `gutlab figures` draws from the obstacle scenario's cells:
# results/prediction_obstacles.png, one bar per information model.
figures:
  - file: prediction_obstacles
    title: "E2 with obstacles (25:25, GUT (FC)) per information model (mean over trials,
      95 % bootstrap CI)"
    groups:
      key: information
      values: {complete: complete, linear: linear, polynomial: polynomial}
    where: {scenario: explore_obstacles, method: gut_fc}
    panels:
      - {name: energy, label: explorer average energy cost, keys: [explorer_avg_energy_cost],
         undefined: no explorers}
      - {name: hp, label: explorer average HP cost, keys: [explorer_avg_hp_cost],
         undefined: no explorers}
      - {name: lost, label: explorers lost per winning round,
         keys: [explorers_lost, lost_explorers], per_win: true, undefined: no win}
