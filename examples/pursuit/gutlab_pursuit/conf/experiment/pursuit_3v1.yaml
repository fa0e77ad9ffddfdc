# E1 of PURSUIT-BRIEF §9: CB, PP and GUT, each at rho = 1.05 and 1.5, seeds 0-9: 60 episodes.
#   gutlab run -m experiment=pursuit_3v1 [trials=3]
#   gutlab tables && gutlab figures   -> results/pursuit_3v1.{csv,md,tex}, _energy.png, _time.png
name: pursuit_3v1
trials: 10
axes:
  scenario: [pursuit_3v1]
  method: [pursuit_cb, pursuit_pp, pursuit_gut]
  scenario.speed_ratio: [1.05, 1.5]
path: [scenario, method, scenario.speed_ratio, seed]
tables:
  - file: pursuit_3v1
    title: "Pursuit, 3 pursuers vs 1 evader (10 trials per row)"
    rows:
      key: method
      header: method
      field: method_label
      blocks:
        - {label: "rho = 1.05:1", where: {speed_ratio: 1.05},
           values: {pursuit_cb: CB, pursuit_pp: PP, pursuit_gut: GUT}}
        - {label: "rho = 1.5:1", where: {speed_ratio: 1.5},
           values: {pursuit_cb: CB, pursuit_pp: PP, pursuit_gut: GUT}}
    where: {scenario: pursuit_3v1}
    metrics:
      - {name: capture_rate, label: capture rate, aggregate: rate, keys: [captured],
         equals: true, interval: none, digits: 2}
      - {name: energy_n, label: energy n, aggregate: count, keys: [pursuer_energy_cost_mean]}
      - {name: energy_mean, label: energy mean, aggregate: mean,
         keys: [pursuer_energy_cost_mean], digits: 2}
      - {name: energy_std, label: energy std, aggregate: std,
         keys: [pursuer_energy_cost_mean], digits: 2}
      - {name: energy_min, label: energy min, aggregate: minimum,
         keys: [pursuer_energy_cost_mean], digits: 2}
      - {name: energy_q1, label: energy q1, aggregate: quantile, q: 0.25,
         keys: [pursuer_energy_cost_mean], digits: 2}
      - {name: energy_median, label: energy median, aggregate: quantile, q: 0.5,
         keys: [pursuer_energy_cost_mean], digits: 2}
      - {name: energy_q3, label: energy q3, aggregate: quantile, q: 0.75,
         keys: [pursuer_energy_cost_mean], digits: 2}
      - {name: energy_max, label: energy max, aggregate: maximum,
         keys: [pursuer_energy_cost_mean], digits: 2}
      - {name: time_n, label: time n, aggregate: count, keys: [capture_time_s]}
      - {name: time_mean, label: time mean (s), aggregate: mean, keys: [capture_time_s],
         digits: 2}
      - {name: time_std, label: time std, aggregate: std, keys: [capture_time_s], digits: 2}
      - {name: time_min, label: time min, aggregate: minimum, keys: [capture_time_s],
         digits: 2}
      - {name: time_q1, label: time q1, aggregate: quantile, q: 0.25, keys: [capture_time_s],
         digits: 2}
      - {name: time_median, label: time median, aggregate: quantile, q: 0.5,
         keys: [capture_time_s], digits: 2}
      - {name: time_q3, label: time q3, aggregate: quantile, q: 0.75, keys: [capture_time_s],
         digits: 2}
      - {name: time_max, label: time max, aggregate: maximum, keys: [capture_time_s],
         digits: 2}
    csv: [speed_ratio, method, method_label, trials, capture_rate, energy_n, energy_mean,
          energy_std, energy_min, energy_q1, energy_median, energy_q3, energy_max, time_n,
          time_mean, time_std, time_min, time_q1, time_median, time_q3, time_max]
    notes:
      - "energy: the pursuers' mean energy cost in a round (10 per metre travelled); time:
        seconds to capture (0.033 s per step), over the captured trials only (time n); std
        is the sample standard deviation, quartiles numpy's linear ones (as the box plots)"
figures:
  - file: pursuit_3v1_energy
    title: "Pursuer average energy cost in a round"
    groups: {key: speed_ratio, values: {1.05: "rho = 1.05:1", 1.5: "rho = 1.5:1"}}
    bars: {key: method, values: {pursuit_cb: CB, pursuit_pp: PP, pursuit_gut: GUT}}
    where: {scenario: pursuit_3v1}
    panels:
      - {label: energy cost, kind: box, keys: [pursuer_energy_cost_mean]}
  - file: pursuit_3v1_time
    title: "Catching time per round (s)"
    groups: {key: speed_ratio, values: {1.05: "rho = 1.05:1", 1.5: "rho = 1.5:1"}}
    bars: {key: method, values: {pursuit_cb: CB, pursuit_pp: PP, pursuit_gut: GUT}}
    where: {scenario: pursuit_3v1}
    panels:
      - {label: time to capture (s), kind: box, keys: [capture_time_s],
         undefined: not captured}
