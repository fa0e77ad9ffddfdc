# Robotarium, 4 explorers vs 3 aliens with simulated obstacle regions and two separate
# encounter regions (brief §8).
# Sources: [§8] the paper's Robotarium constants (brief §8), [code] the authors' ISR 2022
# scripts gut_explore_game / greedy_explore_game (brief §8 [code]), [rps] the official
# Robotarium simulator, [gutlab] our choice where all of them are silent.
# Costs are percent of the robot's own full level, charged per event.
defaults:  # this world's GUT game becomes the config's `game` (a command-line game= wins)
  - override /game@_global_.game: robotarium_multi_fitted
  - _self_

profile: robotarium
name: robotarium_4v3
description: Four explorers in formation route around two regions past two alien groups
game: robotarium_multi_fitted   # [§8] several explorers: level 2 is triangle / diamond
max_steps: 5000               # [code] 5000 iterations of dt 0.033 s
velocity_limit: 0.15          # [code] velocities clipped to 0.15 m/s (rps allows 0.2)
barrier: v2                   # [rps] the official V2 simulator's barrier certificate,
                              #   create_uni_barrier_certificate_with_boundary (gain 150,
                              #   projection 0.03 m, points 0.12 + 2 x 0.03 m apart,
                              #   speeds <= 0.2 m/s inside its QP); legacy: the older
                              #   formulation (gain 100, projection 0.05 m, 0.17 m apart,
                              #   speeds capped at 0.2 before the QP, then at velocity_limit)
sensing: 0.7                  # [code] sensing distance 4v3; also the attack range ([code]
                              #        damage is by proximity inside the sensing distance)
end: all_lost                 # [code] 4v3 ends when all four explorers are lost
goal_radius: 0.65             # [gutlab] the 1v1/1v2 [code] radius (the 4v3 script has none)
replan_every: 100             # [gutlab] re-decide at least every 100 steps while aliens are
                              #          sensed (and whenever the sensed set changes [§5 code])
treasure: [1.3, 0.0]          # [gutlab] the far end of the arena
# [§8] "simulated obstacle regions": the arena is empty, the regions exist only in the script.
# Every robot keeps its projected point obstacle_clearance away from them (barrier rows in
# the certificate) and explorers route around them. [gutlab] geometry: a round "mountain" on
# the straight route and a convex block south of it, so the team must bend its route.
obstacle_clearance: 0.12      # [gutlab] projected point (0.03 m ahead with barrier v2, 0.05 with
                              #          legacy) to region: the robot's centre then stays
                              #          >= 0.09 (0.07) m away, its body outside
obstacles:
  - circle: {center: [-0.45, 0.05], radius: 0.2}
  - polygon: [[0.0, -0.3], [0.3, -0.25], [0.35, -0.6], [0.05, -0.65]]

explorers:
  count: 4                    # [§8]
  start: [-1.0, 0.0]          # [gutlab] leader; the others start in the triangle behind it
  heading: 0.0                # [gutlab] facing the treasure
  speed: 0.1                  # [code] explorer leader speed 4v3
  diamond_pace: 0.75          # [gutlab] the diamond's leader holds back to 0.75 x its speed so
                              #          the trailing triangle keeps up (robotarium_multi)
  formation_spacing: 0.3      # [code] formation spacing 0.3
  avoid_gain: 1.0             # [gutlab] defend posture: weight of the push away from aliens
  energy: 100                 # [§8] explorer energy 100
  hp: 100                     # [§8] explorer HP 100
  move_cost: 0.1              # [§8] 0.1 % energy per moving step ([code]: 10 x distance moved)
  attacked_cost: 0.3          # [§8] 0.3 % HP per attack received ([code]: 0.05 HP per step)

aliens:
  # [§8] two separate encounter regions: a pair north-east of the mountain, one alien
  # south-east of the block ([gutlab] positions)
  posts: [[0.3, 0.5], [0.55, 0.7], [0.8, -0.5]]
  speed: 0.3                  # [code] alien speed 4v3 (then clipped at 0.15)
  energy: 150                 # [§8] alien energy 150
  hp: 150                     # [§8] alien HP 150
  move_cost: 0.1              # [§8] 0.1 % energy per moving step
  attacked_cost: 0.3          # [§8] 0.3 % HP per attack received ([code]: 0.03 HP per step)
  patrol_amplitude: 0.15      # [gutlab] aliens patrol by oscillating ([§5 code]) +-0.15 m in y
  patrol_period: 300          # [gutlab] steps per oscillation (about 10 s)
  mode_period: 20             # [gutlab] each alien redraws follow / retreat every 20 steps
  follow_factor: 2.0          # [gutlab] a following alien chases explorers within 2 x sensing
