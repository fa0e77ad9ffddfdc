# The Explore domain's three-level GUT (brief §4), in the paper's general forms.
#
# Rows are the explorers (the ally), columns the aliens (the adversary). Level 1 is maximised
# (a win probability), levels 2 and 3 are minimised (energy and HP costs). Level 2 has one
# sub-game per level-1 posture, level 3 one per (posture, target) path; a child reads its
# ancestors' ally bindings (f_scale below).
#
# Coefficients: the paper gives only the forms. Where the authors' solver script has a single
# number we use it ([code] a1, b11, b12, b13, abilities, posture multipliers); where it uses a
# table by alien/explorer ratio (a2..a5, level-3 coef) the neutral value 1 stands here, and
# explore_code.yaml has the script's tables. Override any of them: game.params.a1=0.5.
name: explore
description: "Explorers vs aliens: what (attack/defend), whom (target rule), how (groups)"

params:
  # abilities are linear in energy, t = gamma*e (attack), r = delta*e (defence) [code]
  gamma_e: 0.0111
  delta_e: 0.0222
  gamma_a: 0.0107
  delta_a: 0.0143
  # level 1, W = a1 * ((a2 t_e + a3 r_e) / (a4 t_a + a5 r_a)) ^ (m/n)
  a1: 0.3          # [code]
  a2: 1.0
  a3: 1.0
  a4: 1.0
  a5: 1.0
  # level 2, E = b0 + b1 b11 (n-m) d + b2 n m (b12_e f phi_a - b12_a q phi_e) + b3 b13 n d/v
  b0: 0.0
  b1: 1.0
  b2: 1.0
  b3: 1.0
  b11: 3.0         # [code]
  b12_e: 1.0       # [code] explorer
  b12_a: 3.0       # [code] alien
  b13: 5.0         # [code]
  # level 3, H = c0 + c1 rho [k phi_a e_e (gamma_e + delta_e) - g phi_e e_a (gamma_a + delta_a)]
  c0: 0.0
  c1: 1.0
  rho: 1.0

# The decision's inputs, with a default encounter (5 explorers meet 4 aliens). The Explore
# domain fills these from a group's perception; on the command line: game.state.n=7.
state:
  n: 5             # explorers deciding together
  m: 4             # aliens perceived
  e_e: 100.0       # mean explorer energy (percent)
  e_a: 100.0       # mean perceived alien energy (percent)
  phi_e: 28.274    # mean explorer area, pi * 3^2 (Unity radius 3)
  phi_a: 78.540    # mean alien area, pi * 5^2 (Unity radius 5)
  f: 0.01          # explorer unit attack energy cost, percent (§5)
  q: 0.03          # alien unit attack energy cost, percent (§5)
  v: 10.0          # explorer speed (Unity)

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
    measure: won           # gutlab fit: W predicts the engagement's win (0/1)
    ally:        # posture multipliers on the explorers' abilities [code]; action: how to move
      attack: {x_att: 4/3, x_def: 2/3, f_scale: 5/6, action: {mode: attack}}
      defend: {x_att: 2/3, x_def: 4/3, f_scale: 7/6, action: {mode: defend}}
    adversary:   # the same multipliers on the aliens' abilities
      attack: {y_att: 4/3, y_def: 2/3}
      defend: {y_att: 2/3, y_def: 4/3}
    payoff: a1 * ((a2 * t_e * x_att + a3 * r_e * x_def) / (a4 * t_a * y_att + a5 * r_a * y_def)) ** (m / n)

  who:
    question: which alien to engage
    needs: basic
    objective: min
    measure: energy_cost   # gutlab fit: E predicts the explorers' summed energy cost
    # action target: a score over each perceived alien (distance, energy, hp, attack_cost,
    # x, y); the lowest is engaged. ax, ay: where that alien is relative to the group; bx,
    # by: where the explorer the aliens' strategy goes for is. The domain measures them
    # (observe); the numbers here are the defaults `gutlab solve` uses.
    ally:
      nearest: {action: {target: distance}, ax: -8.0, ay: -4.0}
      lowest: {action: {target: energy}, ax: 20.0, ay: 4.0}
      highest: {action: {target: -energy}, ax: 15.0, ay: 5.0}
    adversary:
      nearest: {action: {target: distance}, bx: 7.0, by: 3.0}
      lowest: {action: {target: energy}, bx: -8.0, by: -1.0}
      highest: {action: {target: -energy}, bx: 0.0, by: 7.0}
    observe: {ax: x, ay: y, bx: x, by: y}
    # d: distance between the engaged opponents; f after the parent's posture (f_scale)
    payoff: >-
      b0 + b1 * b11 * (n - m) * sqrt((ax - bx) ** 2 + (ay - by) ** 2)
      + b2 * n * m * (b12_e * f * f_scale * phi_a - b12_a * q * phi_e)
      + b3 * b13 * n * sqrt((ax - bx) ** 2 + (ay - by) ** 2) / v

  how:
    question: how many groups
    needs: safety
    objective: min
    measure: hp_cost       # gutlab fit: H predicts the explorers' summed HP cost
    ally:
      one: {k: 1, action: {groups: 1}}
      two: {k: 2, action: {groups: 2}}
      three: {k: 3, action: {groups: 3}}
    adversary:   # independent aliens all attack; dependent ones follow one leader
      independent: {g: m}
      dependent: {g: 1}
    # the brief's form: it reads no parent binding, so every parent gets the same matrix
    # (solved once, then a cache hit); explore_code.yaml's form reads the posture
    payoff: >-
      c0 + c1 * rho * (k * phi_a * e_e * (gamma_e + delta_e)
      - g * phi_e * e_a * (gamma_a + delta_a))

# `gutlab fit game=explore scenario=explore_25v25` (gutlab/fit.py): the coefficients below are
# fitted to engagements of the world; the others keep their values. Of the scale-redundant
# groups one member stays fixed (a5; b11, b12_*, b13; rho): a free one would only trade off
# against its partner. Bounds are wide; W is a probability, so a1 starts from [code] 0.3.
fit:
  params:
    a1: [0.0, 10.0]
    a2: [0.0, 100.0]
    a3: [0.0, 100.0]
    a4: [0.01, 100.0]
    b0: [-10000.0, 10000.0]
    b1: [-100.0, 100.0]
    b2: [-100.0, 100.0]
    b3: [-100.0, 100.0]
    c0: [-10000.0, 10000.0]
    c1: [-100.0, 100.0]
  ranges:                  # the encounters the design states are drawn from
    n: [1, 8]
    m: [1, 8]
    e_e: [20.0, 100.0]
    e_a: [20.0, 100.0]
  integer: [n, m]
  design: lhs
  states: 16               # override: gutlab fit fit.states=40 fit.samples=8
  samples: 3
  seed: 0
  steps: 1500              # 150 s of world time per engagement: long enough for an
                           # engagement to be decided (at 300 steps 'won' was 0 in almost
                           # every cell, and level 1 could not be fitted: R² 0.16)
  holdout: 0.25            # a quarter of the states is kept out of the fit (agreement)
