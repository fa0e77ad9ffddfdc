# The Robotarium GUT for several explorers (brief §8): level 1 attack / defend (as §4), level
# 2 triangle / diamond formation against alien follow / retreat, with HP payoffs.
#
# Rows are the explorers (the ally), columns the aliens. The state variables are what the
# episode observes when it decides (gutlab.robotarium.episode fills every one of them):
#   n, m        alive explorers deciding, alive aliens sensed
#   e_e, e_a    mean energy of those explorers / aliens (full: 100 / 150)
#   hp_e, hp_a  their mean HP (full: 100 / 150)
#   v           the leader's speed after the 0.15 m/s limit (the triangle's pace)
#   v_diamond   the diamond's pace: the leader holds back so the trailing triangle keeps up
#   v_a         the aliens' speed after the limit
#   s           sensing distance = the distance inside which robots hit each other
#   u_e, u_a    HP one attack takes from an explorer / an alien (0.3 % of the full HP)
#
# Level 1 is the same as robotarium_single.yaml (§4 short form, [code] coefficients x100):
#   W[attack, attack] = 100·1.3·(t_e/t_a)^x    W[attack, defend] = 100·0.7·(t_e/r_a)^x
#   W[defend, attack] = 100·0.6·(r_e/t_a)^x    W[defend, defend] = 100·1.4·(r_e/r_a)^x
# with x = m/n, t = gamma·e (attack ability), r = delta·e (defence ability), [code] values.
#
# Level 2 (safety: HP), from §4's H with k explorers exposed (the "k attacking explorers" of
# H): every sensed alien hits every exposed explorer once per step in range, so the team's
# HP cost is u_e·m·k·T and the payoff is the HP the team keeps:
#   HP = n·hp_e − u_e·m·k·T,   T = min(T_escape, T_kill, T_die)
#   T_escape = s / (dt·max(v_f + sigma·v_a, v_min))   steps to open the sensing distance
#   T_kill = hp_a / (k·u_a)   steps until k explorers together destroy an alien
#   T_die = hp_e / (m·u_e)    steps until an exposed explorer is lost (so HP >= 0)
# triangle ([code] complete graph of 4, compact: all n members within the sensing distance
# of a threat) k = n at the leader's pace v_f = v; diamond ([code] leader plus a triangle of
# followers, elongated) k = (n + 1)/2 ([gutlab]: the leader and half of the trailing triangle
# face a threat) at v_f = v_diamond; sigma: following aliens close in (-1), retreating ones
# open the gap (+1). As in robotarium_single the matrix does not read the posture.
name: robotarium_multi
description: "Robotarium explorer team vs aliens: attack/defend, then triangle/diamond"

params:
  gamma_e: 0.0111   # [code] explorer attack ability per unit energy
  delta_e: 0.0222   # [code] explorer defence ability per unit energy
  gamma_a: 0.0107   # [code] alien attack ability per unit energy
  delta_a: 0.0143   # [code] alien defence ability per unit energy
  w_scale: 100      # [code] level-1 payoff x100
  a_aa: 1.3         # [code] attack row (vs attack, vs defend)
  a_ad: 0.7
  a_da: 0.6         # [code] defend row (vs attack, vs defend)
  a_dd: 1.4
  dt: 0.033         # [code] seconds per step
  v_min: 0.001      # [gutlab] floor of the opening speed (m/s): no division by zero

state:              # defaults: the 4v3 start meeting the northern pair
  n: 4
  m: 2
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

derived:            # [gutlab] energies floored at 1: an exhausted side keeps a finite ratio
  t_e: gamma_e * max(e_e, 1)
  r_e: delta_e * max(e_e, 1)
  t_a: gamma_a * max(e_a, 1)
  r_a: delta_a * max(e_a, 1)

levels:
  what:
    question: attack or defend
    needs: teaming
    objective: max
    measure: won_percent   # gutlab fit: W predicts the engagement's win, in percent (0 or 100)
    ally:        # action: where the leader heads, and whether it keeps away from the aliens
      attack: {action: {heading: weakest}}
      defend: {action: {heading: treasure, avoid: true}}
    adversary: [attack, defend]
    payoff:
      table:
        - ["w_scale * a_aa * (t_e / t_a) ** (m / n)", "w_scale * a_ad * (t_e / r_a) ** (m / n)"]
        - ["w_scale * a_da * (r_e / t_a) ** (m / n)", "w_scale * a_dd * (r_e / r_a) ** (m / n)"]

  formation:
    question: triangle or diamond
    needs: safety
    objective: max
    measure: hp_kept       # gutlab fit: the HP the explorers keep
    ally:
      triangle: {k: n, v_f: v, action: {formation: triangle}}
      diamond: {k: (n + 1) / 2, v_f: v_diamond, action: {formation: diamond, speed: pace}}
    adversary:
      follow: {sigma: -1}
      retreat: {sigma: 1}
    payoff: >-
      n * hp_e - u_e * m * k * min(s / (dt * max(v_f + sigma * v_a, v_min)),
      hp_a / (k * u_a), hp_e / (m * u_e))

# `gutlab fit scenario=robotarium_4v3 game.state.m=3` (gutlab/fit.py; an engagement has the scenario's robot
# counts, so the state's n and m must be them): the level-1 coefficients are fitted to
# engagements of the world (w_scale stays: it only scales them); level 2 has no free
# coefficient, its measure gives the report's R² and agreement.
fit:
  params:
    a_aa: [0.0, 10.0]
    a_ad: [0.0, 10.0]
    a_da: [0.0, 10.0]
    a_dd: [0.0, 10.0]
  ranges:                  # the start's levels the design states are drawn from
    e_e: [20.0, 100.0]
    e_a: [30.0, 150.0]
    hp_e: [20.0, 100.0]
    hp_a: [30.0, 150.0]
  design: lhs
  states: 12
  samples: 4
  seed: 0
  steps: 2000              # 66 s of robot time per engagement (an episode: at most 5000)
  holdout: 0.25
