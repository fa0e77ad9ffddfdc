# The Robotarium GUT for one explorer (brief §8): level 1 attack / defend (as §4), level 2
# change_speed / change_direction against alien follow / retreat, with HP payoffs.
#
# Rows are the explorer (the ally), columns the aliens. The state variables are what the
# episode observes when it decides (gutlab.robotarium.episode fills every one of them):
#   n, m        alive explorers deciding, alive aliens sensed
#   e_e, e_a    mean energy of those explorers / aliens (full: 100 / 150)
#   hp_e, hp_a  their mean HP (full: 100 / 150)
#   v, v_fast   the leader's speed after velocity_limit, and its change_speed speed:
#               speed_boost x v, capped at the robots' own 0.2 m/s
#   v_a         the aliens' speed after the limit
#   s           sensing distance = the distance inside which robots hit each other
#   u_e, u_a    HP one attack takes from an explorer / an alien (0.3 % of the full HP)
#
# Level 1 (teaming: win chance), the §4 short form W = a·(t_e/t_a)^(m/n) with the [code]
# coefficient a of each cell: rows attack (1.3, 0.7), defend (0.6, 1.4), payoff x100. The
# abilities compared are the ones each posture uses ([gutlab] reading of the [code] rows):
# an attacking side its attack ability t = gamma·e, a defending side its defence r = delta·e
# ([code] gamma, delta). So, with x = m/n:
#   W[attack, attack] = 100·1.3·(t_e/t_a)^x    W[attack, defend] = 100·0.7·(t_e/r_a)^x
#   W[defend, attack] = 100·0.6·(r_e/t_a)^x    W[defend, defend] = 100·1.4·(r_e/r_a)^x
#
# Level 2 (safety: HP), from §4's H: expected hits are Poisson counts, here one hit per step
# from every sensed alien while it is within the sensing distance, so the HP cost is
# u_e·m·T for T steps in range, and the payoff is the HP the explorer keeps:
#   HP = n·hp_e − u_e·m·T,   T = min(T_escape, T_kill, T_die)
#   T_escape = s / (dt·max(v_f + sigma·v_a, v_min))   steps to open the sensing distance
#   T_kill = hp_a / u_a      steps until the alien is lost (the fight ends)
#   T_die = hp_e / (m·u_e)   steps until the explorer is lost (so HP >= 0)
# with the explorer's speed away v_f: change_speed = v_fast; change_direction = (2/pi)·v, the
# mean progress of a heading drawn uniformly in the half-plane toward the goal (what the
# episode's change_direction does); sigma: a following alien closes in (-1), a retreating
# one opens the gap (+1). The matrix does not read the level-1 posture, so both level-2
# sub-games are the same matrix (solved once, then a cache hit); the posture changes the
# motion instead (where the leader heads, see gutlab.robotarium.episode).
name: robotarium_single
description: "One Robotarium explorer vs aliens: attack/defend, then change speed/direction"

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

state:              # defaults: the 1v1 start (full levels, speeds after the limit)
  n: 1
  m: 1
  e_e: 100.0
  e_a: 150.0
  hp_e: 100.0
  hp_a: 150.0
  v: 0.15
  v_fast: 0.2
  v_a: 0.09
  s: 0.3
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

  how:
    question: change speed or change direction
    needs: safety
    objective: max
    measure: hp_kept       # gutlab fit: the HP the explorers keep
    ally:
      change_speed: {v_f: v_fast, action: {speed: boost}}
      change_direction: {v_f: 2 / pi * v, action: {wander: true}}
    adversary:
      follow: {sigma: -1}
      retreat: {sigma: 1}
    payoff: >-
      n * hp_e - u_e * m * min(s / (dt * max(v_f + sigma * v_a, v_min)),
      hp_a / u_a, hp_e / (m * u_e))

# `gutlab fit scenario=robotarium_1v1` (gutlab/fit.py; an engagement has the scenario's robot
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
