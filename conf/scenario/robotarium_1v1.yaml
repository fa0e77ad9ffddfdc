# Robotarium, 1 explorer vs 1 alien, no obstacles (brief §8).
# Sources: [§8] the paper's Robotarium constants (brief §8), [code] the authors' ISR 2022
# scripts gut_explore_game / greedy_explore_game (brief §8 [code]), [rps] the official
# Robotarium simulator, [gutlab] our choice where all of them are silent.
# Costs are percent of the robot's own full level, charged per event.
defaults:  # this world's GUT game becomes the config's `game` (a command-line game= wins)
  - override /game@_global_.game: robotarium_single_fitted
  - _self_

profile: robotarium
name: robotarium_1v1
description: One explorer crosses the arena to a treasure past one alien
game: robotarium_single_fitted  # [§8] one explorer: level 2 is change_speed / change_direction
max_steps: 5000               # [code] 5000 iterations of dt 0.033 s
velocity_limit: 0.15          # [code] velocities clipped to 0.15 m/s (rps allows 0.2)
barrier: v2                   # [rps] the official V2 simulator's barrier certificate,
                              #   create_uni_barrier_certificate_with_boundary (gain 150,
                              #   projection 0.03 m, points 0.12 + 2 x 0.03 m apart,
                              #   speeds <= 0.2 m/s inside its QP); legacy: the older
                              #   formulation (gain 100, projection 0.05 m, 0.17 m apart,
                              #   speeds capped at 0.2 before the QP, then at velocity_limit)
sensing: 0.3                  # [code] sensing distance 1v1; also the attack range ([code]
                              #        damage is by proximity inside the sensing distance)
end: first_lost               # [code] ends when an explorer's HP <= 0 (1v1, 1v2)
goal_radius: 0.65             # [code] won within 0.65 m of the treasure (1v1, 1v2)
replan_every: 100             # [gutlab] re-decide at least every 100 steps while aliens are
                              #          sensed (and whenever the sensed set changes [§5 code])
waypoint_period: 20           # [code] change_direction redraws its random point every 20 steps
treasure: [1.3, 0.0]          # [gutlab] the far end of the arena, 2.6 m from the start
obstacles: []                 # [§8] no obstacles in 1v1

explorers:
  count: 1                    # [§8]
  start: [-1.3, 0.0]          # [gutlab] the near end of the arena
  heading: 0.0                # [gutlab] facing the treasure
  speed: 0.2                  # [code] explorer leader speed 1v1 (then clipped at 0.15)
  speed_boost: 1.5            # [code] change_speed heads for the goal 1.5x faster (1v1)
                              # [gutlab] boost = speed_boost x the normal (clipped) speed, capped
                              #   at the robots' own 0.2 m/s [rps], not at velocity_limit: with
                              #   that cap the boost would be the normal speed (no effect)
  avoid_gain: 1.0             # [gutlab] defend posture: weight of the push away from aliens
  energy: 100                 # [§8] explorer energy 100
  hp: 100                     # [§8] explorer HP 100
  move_cost: 0.1              # [§8] 0.1 % energy per moving step ([code]: 10 x distance moved)
  attacked_cost: 0.3          # [§8] 0.3 % HP per attack received ([code]: 0.05 HP per step)

aliens:
  posts: [[0.1, 0.05]]        # [gutlab] on the straight route, a little past the middle
  speed: 0.09                 # [code] alien speed 1v1
  energy: 150                 # [§8] alien energy 150
  hp: 150                     # [§8] alien HP 150
  move_cost: 0.1              # [§8] 0.1 % energy per moving step
  attacked_cost: 0.3          # [§8] 0.3 % HP per attack received ([code]: 0.03 HP per step)
  patrol_amplitude: 0.2       # [gutlab] aliens patrol by oscillating ([§5 code]) +-0.2 m in y
  patrol_period: 300          # [gutlab] steps per oscillation (about 10 s)
  mode_period: 20             # [gutlab] each alien redraws follow / retreat every 20 steps
  follow_factor: 2.0          # [gutlab] a following alien chases explorers within 2 x sensing
