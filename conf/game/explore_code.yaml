# The Explore tree with the authors' solver-script coefficients ([code], brief §4):
# a2..a5 and the level-3 area coefficients by the alien/explorer ratio m/n, payoffs x1000,
# d = half the distance between the engaged opponents, Poisson sums truncated at 99 terms.
# Use it with `gutlab solve game=explore_code`; explore.yaml holds the paper's general forms.
# The script's defects listed in the brief (transposed level 1, aliased targets, skipped
# levels) are not reproduced: only its numbers are.
name: explore_code
description: "Explorers vs aliens, with the authors' [code] coefficient tables"

params:
  # abilities are linear in energy, t = gamma*e (attack), r = delta*e (defence) [code]
  gamma_e: 0.0111
  delta_e: 0.0222
  gamma_a: 0.0107
  delta_a: 0.0143
  # level 1, W = scale a1 ((a2 t_e + a3 r_e) / (a4 t_a + a5 r_a)) ^ (m/n)
  a1: 0.3          # [code]
  scale: 1000.0    # [code] payoffs x1000
  # level 2, E = b0 + b1 b11 (n-m) d + b2 n m (b12_e f phi_a - b12_a q phi_e) + b3 b13 n d/v
  b0: 0.0
  b1: 1.0
  b2: 1.0
  b3: 1.0
  b11: 3.0         # [code]
  b12_e: 1.0       # [code] explorer
  b12_a: 3.0       # [code] alien
  b13: 5.0         # [code]

# The decision's inputs, with a default encounter (5 explorers meet 4 aliens). A simulator
# fills these from a group's perception; on the command line: game.state.n=7.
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
  # the alien each explorer target rule picks: position relative to the group, and energy
  # (the energies are not read by these forms; a game weighing targets by energy can)
  xa_nearest: -8.0
  ya_nearest: -4.0
  ea_nearest: 80.0
  xa_lowest: 20.0
  ya_lowest: 4.0
  ea_lowest: 60.0
  xa_highest: 15.0
  ya_highest: 5.0
  ea_highest: 100.0
  # the explorer each alien target rule picks: position in the same frame, energy
  xe_nearest: 7.0
  ye_nearest: 3.0
  ee_nearest: 90.0
  xe_lowest: -8.0
  ye_lowest: -1.0
  ee_lowest: 70.0
  xe_highest: 0.0
  ye_highest: 7.0
  ee_highest: 100.0

derived:
  # [code] a2..a5 by alien/explorer ratio: <=1/5, <=1/3, <=4/9, otherwise
  a2: piecewise(m / n, 1/5, 1.3, 1/3, 0.3, 4/9, 1.1, 0.9)
  a3: piecewise(m / n, 1/5, 0.5, 1/3, 0.5, 4/9, 0.3, 0.7)
  a4: piecewise(m / n, 1/5, 0.8, 1/3, 1.0, 4/9, 1.3, 1.1)
  a5: piecewise(m / n, 1/5, 1.3, 1/3, 0.8, 4/9, 0.8, 0.6)
  t_e: gamma_e * e_e
  r_e: delta_e * e_e
  t_a: gamma_a * e_a
  r_a: delta_a * e_a

levels:
  what:
    question: attack or defend
    needs: teaming
    objective: max
    ally:        # posture multipliers on the explorers' abilities [code]
      attack: {x_att: 4/3, x_def: 2/3, f_scale: 5/6}
      defend: {x_att: 2/3, x_def: 4/3, f_scale: 7/6}
    adversary:   # the same multipliers on the aliens' abilities
      attack: {y_att: 4/3, y_def: 2/3}
      defend: {y_att: 2/3, y_def: 4/3}
    payoff: scale * a1 * ((a2 * t_e * x_att + a3 * r_e * x_def) / (a4 * t_a * y_att + a5 * r_a * y_def)) ** (m / n)

  who:
    question: which alien to engage
    needs: basic
    objective: min
    ally:        # the alien the explorers engage (where it is, relative to the group)
      nearest: {ax: xa_nearest, ay: ya_nearest}
      lowest: {ax: xa_lowest, ay: ya_lowest}
      highest: {ax: xa_highest, ay: ya_highest}
    adversary:   # the explorer the aliens go for
      nearest: {bx: xe_nearest, by: ye_nearest}
      lowest: {bx: xe_lowest, by: ye_lowest}
      highest: {bx: xe_highest, by: ye_highest}
    # [code] d = half the distance between the engaged opponents; communication rounds are a
    # Poisson count with mean d/v, summed to 99 terms; f after the parent's posture (f_scale)
    payoff: >-
      scale * (b0 + b1 * b11 * (n - m) * sqrt((ax - bx) ** 2 + (ay - by) ** 2) / 2
      + b2 * n * m * (b12_e * f * f_scale * phi_a - b12_a * q * phi_e)
      + b3 * b13 * n * poisson_mean(sqrt((ax - bx) ** 2 + (ay - by) ** 2) / 2 / v))

  how:
    question: how many groups
    needs: safety
    objective: min
    ally:        # [code] area coefficient of the aliens' targets by m/n: <=1/5, <=1/3, otherwise
      one: {k: 1, coef: "piecewise(m / n, 1/5, 0.3, 1/3, 1.3, 1)"}
      two: {k: 2, coef: "piecewise(m / n, 1/5, 0.5, 1/3, 0.5, 1)"}
      three: {k: 3, coef: "piecewise(m / n, 1/5, 1.0, 1/3, 0.8, 1)"}
    adversary:   # independent aliens all attack; dependent ones follow one leader
      independent: {g: m}
      dependent: {g: 1}
    # [code] H = k 3 (t + r)_explorers phi_a - g 1 (t + r)_aliens coef n phi_e, x1000
    payoff: >-
      scale * (k * 3 * e_e * (x_att * gamma_e + x_def * delta_e) * phi_a
      - g * 1 * e_a * (gamma_a + delta_a) * coef * n * phi_e)
