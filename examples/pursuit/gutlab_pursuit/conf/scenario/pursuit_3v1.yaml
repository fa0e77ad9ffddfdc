# 3 pursuers vs 1 evader on the Robotarium (PURSUIT-BRIEF §7-§9, the paper's E1).
# Sources: [§n] the brief's paper-faithful default, [code] the authors' scripts, [ours] our
# choice where both are silent.
defaults:  # this world's game becomes the config's `game` (a command-line game= wins)
  - override /game@_global_.game: pursuit
  - _self_

profile: pursuit
name: pursuit_3v1
description: Three pursuers encircle and catch a random-waypoint evader
game: pursuit
max_steps: 5000         # [code] 5000 steps of 0.033 s (about 165 s); then a timeout
speed_ratio: 1.05       # [§1] v_p = rho · v_e; the experiment sweeps 1.05 and 1.5
speed_ratio_mode: si_limit  # [§7 ours] the pursuers' SI speed limit is speed_ratio x the
                        # evader's; unicycle_multiplier: (v, w) x speed_ratio after the map [code]
evader_speed: 0.1       # [code] every robot's single-integrator speed is clipped to 0.1 m/s
decide_every: 1         # [code] GUT re-decides every step
capture:
  rule: all             # [§8] every pursuer within the threshold (mean: the code's baselines)
  threshold: 0.33       # [code] the most common number of the scripts (m, centre to centre)
formations:
  circle: 0.2           # [code] slot radius (m), pursuer i at angle 2·pi·i/n
  semicircle: 0.3       # [ours] half ring (m) facing away from the nearest wall
  semicircle_geometry: half_ring  # [ours]; code_line: the code's tangent line of points [code]
evader:
  start: [-0.5, 0.121, 0.0]            # [code] 3v1 initial pose
  waypoint_period: 20                  # [code] a new random waypoint every 20 steps
  waypoint_box: [-1.4, 1.4, -1.4, 1.4] # [code] drawn from the job's generator
pursuers:
  start: [[0.0, 0.8, 0.0], [-1.4, -0.8, 0.0], [1.4, -0.8, 0.0]]  # [code] 3v1 initial poses
energy:
  initial: 100          # [code]
  per_metre: 10         # [code] energy -= 10 x metres moved
