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
# The table `gutlab tables` writes from the rows (schema: gutlab/tables.py).
tables:
  - file: robotarium
    title: Robotarium
    rows:
      key: scenario
      header: scenario
      field: ratio
      values: {robotarium_1v1: 1e vs 1a, robotarium_1v2: 1e vs 2a, robotarium_4v3: 4e vs 3a}
    columns:
      key: method
      values: {random: Random, greedy: Greedy, gut: GUT}
    metrics:
      - {name: wr, label: win rate, aggregate: rate, interval: wilson, digits: 2,
         show_n: when_short}
      - {name: lost, field: lost_mean, label: lost explorers per round,
         keys: [explorers_lost, lost_explorers], aggregate: mean, interval: bootstrap, digits: 2}
      - {name: lost_per_win, keys: [explorers_lost, lost_explorers], aggregate: mean,
         per_win: true, interval: none, hidden: true}
    notes:
      - "win rate [Wilson 95 %]; lost explorers: mean per round (trial) [percentile bootstrap
        95 % over trials, {resamples} resamples, seed {seed}]"
      - "(n=k) marks a cell with fewer trials than asked for"
  - file: robotarium_decision_mix
    title: "Robotarium: what the methods did"
    rows:
      key: scenario
      header: scenario
      field: ratio
      values: {robotarium_1v1: 1e vs 1a, robotarium_1v2: 1e vs 2a, robotarium_4v3: 4e vs 3a}
    columns:
      key: method
      values: {random: Random, greedy: Greedy, gut: GUT}
    metrics:
      - {name: attack, label: attack share, keys: [attack_share], aggregate: mean,
         interval: none, digits: 2}
    notes:
      - "What the methods did (issue 11): attack share = the share of a round's decisions
        that head for an alien, a mean over trials"
# The figure `gutlab figures` draws from the same cells: results/robotarium_costs.png. The rows
# hold team costs; divide_by gives each scenario's explorer count for the per-explorer average.
figures:
  - file: robotarium_costs
    title: "Robotarium (mean over trials, 95 % bootstrap CI)"
    groups:
      key: scenario
      values: {robotarium_1v1: 1e vs 1a, robotarium_1v2: 1e vs 2a, robotarium_4v3: 4e vs 3a}
    bars:
      key: method
      values: {random: Random, greedy: Greedy, gut: GUT}
    panels:
      - label: explorer average energy cost
        keys: [system_energy_cost, energy_cost]
        divide_by: {key: scenario, values: {robotarium_1v1: 1, robotarium_1v2: 1,
                                            robotarium_4v3: 4}}
        undefined: no energy cost
      - label: explorer average HP cost
        keys: [system_hp_cost, hp_cost]
        divide_by: {key: scenario, values: {robotarium_1v1: 1, robotarium_1v2: 1,
                                            robotarium_4v3: 4}}
        undefined: no HP cost
      - {label: time to finish (s), keys: [time, seconds], undefined: no time}
