# The pursuers' two-level GUT (PURSUIT-BRIEF §2): costs, so both levels minimise.
#
# Level 1 (formation) plays circle / semicircle against the evader's infiltrate / escape with
# the paper's expected energy E(e) = alpha_k · d_f (Eq. B.1): d_f is what the domain measures
# for each formation (metres from each pursuer to its slot, summed), alpha_k a coefficient of
# the evader's strategy ([ours] 0.8 and 1.2).
# Level 2 (approach) has one sub-game per level-1 *cell* (branch: cell, brief §2.2): pure
# pursuit / constant bearing against change of direction / change of speed, with
# E(d) = beta_k · d_a (Eq. B.2), d_a the distance that approach covers toward the slots of
# the cell's formation (the level-1 strategy's observed d_pp / d_cb), beta_k drawn once per
# decision from the job's generator ([ours] N(1.2, 0.1²), N(0.8, 0.1²)).
#
# Each matrix is an outer product of a positive coefficient and a distance, so it has a pure
# saddle: the pursuers take the smaller distance, the evader the larger coefficient; alpha
# and beta change the game's value, never the pursuers' choice (brief §2.1).
name: pursuit
description: "Cooperative pursuit: formation (circle/semicircle), then approach (PP/CB)"

params:
  alpha_inf: 0.8    # [ours] infiltrating brings the evader toward the pursuers
  alpha_esc: 1.2    # [ours] escaping lengthens their travel

draws:              # drawn once per decision from the episode's generator
  beta_dir: {normal: [1.2, 0.1]}   # [ours] mean: the code's change_direction factor
  beta_spd: {normal: [0.8, 0.1]}   # [ours] mean: the code's change_speed factor

levels:
  formation:
    question: which encirclement tactic to use
    objective: min
    ally:           # the defaults stand in until the domain measures them (gutlab solve)
      circle: {d_form: 1.0, d_pp: 1.0, d_cb: 0.9, action: {formation: circle}}
      semicircle: {d_form: 1.2, d_pp: 1.2, d_cb: 1.1, action: {formation: semicircle}}
    adversary:
      infiltrate: {alpha: alpha_inf}
      escape: {alpha: alpha_esc}
    observe: {d_form: formation_distance, d_pp: pp_distance, d_cb: cb_distance}
    payoff: alpha * d_form

  approach:
    question: how to approach the slots
    objective: min
    branch: cell
    ally:
      pp: {d_a: d_pp, action: {approach: pp}}
      cb: {d_a: d_cb, action: {approach: cb}}
    adversary:
      change_direction: {beta: beta_dir}
      change_speed: {beta: beta_spd}
    payoff: beta * d_a
