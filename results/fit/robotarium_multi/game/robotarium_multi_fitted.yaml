# Fitted by `gutlab fit` from game 'robotarium_multi' against scenario 'robotarium_4v3'.
# Design: lhs, 12 states (held out: 3), 4 samples per cell, 2000 steps per engagement, 384 engagements.
# Seeds: SeedSequence(0, spawn_key=(state, level, row, column, sample)).
# Residuals: chi2 1.165e+04 over 72 cells (in standard errors); per level:
#   what (won_percent): r2 -0.710, agreement n/a (0 informative held-out sub-games)
#   formation (hp_kept): r2 0.815, agreement n/a (0 informative held-out sub-games)
# Fitted params: a_aa 1.3 -> 0.3413 (se 2), a_ad 0.7 -> 0.4242 (se 2.5), a_da 0.6 -> 0.2029 (se 1.2), a_dd 1.4 -> 0.2522 (se 1.5)
name: robotarium_multi_fitted
description: 'Robotarium explorer team vs aliens: attack/defend, then triangle/diamond'
params:
  gamma_e: 0.0111
  delta_e: 0.0222
  gamma_a: 0.0107
  delta_a: 0.0143
  w_scale: 100
  a_aa: 0.34130014
  a_ad: 0.42422931
  a_da: 0.20293828
  a_dd: 0.25224901
  dt: 0.033
  v_min: 0.001
state:
  n: 4
  m: 3
  e_e: 100.0
  e_a: 150.0
  hp_e: 100.0
  hp_a: 150.0
  v: 0.1
  v_diamond: 0.075
  v_a: 0.15
  s: 0.7
  u_e: 0.3
  u_a: 0.45
derived:
  t_e: gamma_e * max(e_e, 1)
  r_e: delta_e * max(e_e, 1)
  t_a: gamma_a * max(e_a, 1)
  r_a: delta_a * max(e_a, 1)
levels:
  what:
    question: attack or defend
    needs: teaming
    objective: max
    measure: won_percent
    ally:
      attack:
        action:
          heading: weakest
      defend:
        action:
          heading: treasure
          avoid: true
    adversary:
    - attack
    - defend
    payoff:
      table:
      - - w_scale * a_aa * (t_e / t_a) ** (m / n)
        - w_scale * a_ad * (t_e / r_a) ** (m / n)
      - - w_scale * a_da * (r_e / t_a) ** (m / n)
        - w_scale * a_dd * (r_e / r_a) ** (m / n)
  formation:
    question: triangle or diamond
    needs: safety
    objective: max
    measure: hp_kept
    ally:
      triangle:
        k: n
        v_f: v
        action:
          formation: triangle
      diamond:
        k: (n + 1) / 2
        v_f: v_diamond
        action:
          formation: diamond
          speed: pace
    adversary:
      follow:
        sigma: -1
      retreat:
        sigma: 1
    payoff: n * hp_e - u_e * m * k * min(s / (dt * max(v_f + sigma * v_a, v_min)), hp_a / (k * u_a), hp_e
      / (m * u_e))
fit:
  params:
    a_aa:
    - 0.0
    - 10.0
    a_ad:
    - 0.0
    - 10.0
    a_da:
    - 0.0
    - 10.0
    a_dd:
    - 0.0
    - 10.0
  ranges:
    e_e:
    - 20.0
    - 100.0
    e_a:
    - 30.0
    - 150.0
    hp_e:
    - 20.0
    - 100.0
    hp_a:
    - 30.0
    - 150.0
  design: lhs
  states: 12
  samples: 4
  seed: 0
  steps: 2000
  holdout: 0.25
