# Fitted by `gutlab fit` from game 'explore' against scenario 'explore_25v25'.
# Design: lhs, 16 states (held out: 4), 3 samples per cell, 1500 steps per engagement, 912 engagements.
# Seeds: SeedSequence(0, spawn_key=(state, level, row, column, sample)).
# Residuals: chi2 1940 over 228 cells (in standard errors); per level:
#   what (won): r2 0.620, agreement 1.00 (1 informative held-out sub-games)
#   who (energy_cost): r2 0.150, agreement 0.50 (2 informative held-out sub-games)
#   how (hp_cost): r2 0.020, agreement 1.00 (2 informative held-out sub-games)
# Fitted params: a1 0.3 -> 1.951 (se 0.81), a2 1 -> 0.04323 (se 0.14), a3 1 -> 0.004048 (se 0.045), a4 1 -> 1.622 (se 9.8), b0 0 -> 32.04 (se 22), b1 1 -> 0.02568 (se 0.032), b2 1 -> -0.3543 (se 0.52)
name: explore_fitted
description: 'Explorers vs aliens: what (attack/defend), whom (target rule), how (groups)'
params:
  gamma_e: 0.0111
  delta_e: 0.0222
  gamma_a: 0.0107
  delta_a: 0.0143
  a1: 1.9508493
  a2: 0.043232699
  a3: 0.0040481603
  a4: 1.6216345
  a5: 1.0
  b0: 32.044778
  b1: 0.025684783
  b2: -0.35425266
  b3: 0.27279571
  b11: 3.0
  b12_e: 1.0
  b12_a: 3.0
  b13: 5.0
  c0: 93.531921
  c1: -0.10227857
  rho: 1.0
state:
  n: 5
  m: 4
  e_e: 100.0
  e_a: 100.0
  phi_e: 28.274
  phi_a: 78.54
  f: 0.01
  q: 0.03
  v: 10.0
derived:
  t_e: gamma_e * e_e
  r_e: delta_e * e_e
  t_a: gamma_a * e_a
  r_a: delta_a * e_a
levels:
  what:
    question: attack or defend
    needs: teaming
    objective: max
    measure: won
    ally:
      attack:
        x_att: 4/3
        x_def: 2/3
        f_scale: 5/6
        action:
          mode: attack
      defend:
        x_att: 2/3
        x_def: 4/3
        f_scale: 7/6
        action:
          mode: defend
    adversary:
      attack:
        y_att: 4/3
        y_def: 2/3
      defend:
        y_att: 2/3
        y_def: 4/3
    payoff: a1 * ((a2 * t_e * x_att + a3 * r_e * x_def) / (a4 * t_a * y_att + a5 * r_a * y_def)) ** (m
      / n)
  who:
    question: which alien to engage
    needs: basic
    objective: min
    measure: energy_cost
    ally:
      nearest:
        action:
          target: distance
        ax: -8.0
        ay: -4.0
      lowest:
        action:
          target: energy
        ax: 20.0
        ay: 4.0
      highest:
        action:
          target: -energy
        ax: 15.0
        ay: 5.0
    adversary:
      nearest:
        action:
          target: distance
        bx: 7.0
        by: 3.0
      lowest:
        action:
          target: energy
        bx: -8.0
        by: -1.0
      highest:
        action:
          target: -energy
        bx: 0.0
        by: 7.0
    observe:
      ax: x
      ay: y
      bx: x
      by: y
    payoff: b0 + b1 * b11 * (n - m) * sqrt((ax - bx) ** 2 + (ay - by) ** 2) + b2 * n * m * (b12_e * f
      * f_scale * phi_a - b12_a * q * phi_e) + b3 * b13 * n * sqrt((ax - bx) ** 2 + (ay - by) ** 2) /
      v
  how:
    question: how many groups
    needs: safety
    objective: min
    measure: hp_cost
    ally:
      one:
        k: 1
        action:
          groups: 1
      two:
        k: 2
        action:
          groups: 2
      three:
        k: 3
        action:
          groups: 3
    adversary:
      independent:
        g: m
      dependent:
        g: 1
    payoff: c0 + c1 * rho * (k * phi_a * e_e * (gamma_e + delta_e) - g * phi_e * e_a * (gamma_a + delta_a))
fit:
  params:
    a1:
    - 0.0
    - 10.0
    a2:
    - 0.0
    - 100.0
    a3:
    - 0.0
    - 100.0
    a4:
    - 0.01
    - 100.0
    b0:
    - -10000.0
    - 10000.0
    b1:
    - -100.0
    - 100.0
    b2:
    - -100.0
    - 100.0
    b3:
    - -100.0
    - 100.0
    c0:
    - -10000.0
    - 10000.0
    c1:
    - -100.0
    - 100.0
  ranges:
    n:
    - 1
    - 8
    m:
    - 1
    - 8
    e_e:
    - 20.0
    - 100.0
    e_a:
    - 20.0
    - 100.0
  integer:
  - n
  - m
  design: lhs
  states: 16
  samples: 3
  seed: 0
  steps: 1500
  holdout: 0.25
