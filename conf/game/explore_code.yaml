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
    ally:        # posture multipliers on the explorers' abilities [code]; action: how to move
      attack: {x_att: 4/3, x_def: 2/3, f_scale: 5/6, action: {mode: attack}}
      defend: {x_att: 2/3, x_def: 4/3, f_scale: 7/6, action: {mode: defend}}
    adversary:   # the same multipliers on the aliens' abilities
      attack: {y_att: 4/3, y_def: 2/3}
      defend: {y_att: 2/3, y_def: 4/3}
    payoff: scale * a1 * ((a2 * t_e * x_att + a3 * r_e * x_def) / (a4 * t_a * y_att + a5 * r_a * y_def)) ** (m / n)

  who:
    question: which alien to engage
    needs: basic
    objective: min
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
      one: {k: 1, action: {groups: 1}, coef: "piecewise(m / n, 1/5, 0.3, 1/3, 1.3, 1)"}
      two: {k: 2, action: {groups: 2}, coef: "piecewise(m / n, 1/5, 0.5, 1/3, 0.5, 1)"}
      three: {k: 3, action: {groups: 3}, coef: "piecewise(m / n, 1/5, 1.0, 1/3, 0.8, 1)"}
    adversary:   # independent aliens all attack; dependent ones follow one leader
      independent: {g: m}
      dependent: {g: 1}
    # [code] H = k 3 (t + r)_explorers phi_a - g 1 (t + r)_aliens coef n phi_e, x1000
    payoff: >-
      scale * (k * 3 * e_e * (x_att * gamma_e + x_def * delta_e) * phi_a
      - g * 1 * e_a * (gamma_a + delta_a) * coef * n * phi_e)
