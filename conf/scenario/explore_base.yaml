# The Explore world's shared defaults (brief §2, §5, §7). Every ratio file starts with
#   defaults: [explore_base, _self_]
# and overrides only what differs. Sources: [§5] = paper constant (brief §5 table),
# [code] = authors' Unity scene (brief §5 [code]), [gutlab] = our choice where both are silent.
# Costs are percent of the full level (energy and HP start at 100), charged per event.
profile: explore
name: explore_25v25
description: Explorers reach a treasure while aliens try to stop them (no obstacles)
alien_policy: random          # [§7] E1: aliens act by a self-interested random strategy
information: complete     # [§7] E2: complete | linear | polynomial (the predictor plugin)
dt: 0.1                       # [gutlab] seconds per step; speeds below are units per second
max_steps: 3000               # [gutlab] 300 s; reaching the time limit is outcome "timeout"
events_per_step: 5            # [code] Unity charges per physics frame, 50 per s: 5 per 0.1 s step
stalemate_steps: 100          # [gutlab] no move and no attack for this long ends the episode as
                              # "stalemate" (never a win): longer than every re-decision period
                              # (alien_redecide_every 50), so such a world cannot change by itself

arena:
  width: 1000                 # [code] 1000 x 1000 ground
  height: 1000

treasure:
  position: [500, 600]        # [code] 200 units ahead of the start
  radius: 10                  # [gutlab] reached when an explorer's centre is this close
  guard_radius: 30            # [gutlab] a win needs an explorer at the treasure and no active
                              # alien this close to it (brief §2: aliens try to stop the
                              # explorers; the task is the treasure, not a touch). The world's
                              # one difficulty knob, chosen by `gutlab calibrate` against a
                              # random team only: results/calibration/ (frozen here)

explorers:
  count: 25                   # [§7] overridden by each ratio file
  start: [500, 400]           # [gutlab] centre of the starting patrol formation
  radius: 3                   # [code]
  speed: 10                   # [code] units per second, constant
  perception: 15              # [code] sensing radius
  attack_range: 12            # [code]
  communication: 1000         # [code] effectively full
  energy: 100                 # [§5] all explorers start with equal energy and HP
  hp: 100
  retreat_hp: 10              # [code] HP <= 10 retreats to a safe spot (the start)
  flee_factor: 1              # [gutlab] explorers retreat at their normal speed
  costs:
    move: 0.015               # [§5] energy per step moved
    communicate: 0.006        # [§5] energy per communication round
    attack: 0.01              # [§5] energy per attack made
    attacked: 0.15            # [§5] HP per attack received (aliens 3x as capable: 0.15 vs 0.05)

aliens:                       # [§5] aliens do not communicate: no communication keys
  count: 25                   # [§7] overridden by each ratio file
  radius: 5                   # [code]
  speed: 5                    # [code]
  flee_factor: 3              # [code] x3 when fleeing (retreat, or policy action "flee")
  perception: 30              # [code] about 30
  attack_range: 10            # [code]
  energy: 100                 # [gutlab] same full levels as explorers
  hp: 100
  retreat_hp: 10              # [code] HP <= 10 retreats (to its spawn point)
  costs:
    move: 0.015               # [§5] not given for aliens; the explorer value. Paid for every step
                              # an alien moves, its patrol oscillation included: a guard walking
                              # its beat tires (about 1330 steps of walking empty a full level)
    attack: 0.03              # [§5] energy per attack made
    attacked: 0.05            # [§5] HP per attack received
  spawn:
    center: [500, 600]        # [gutlab] aliens guard the treasure's surroundings
    half_size: [150, 100]     # [gutlab] uniform in this box, clipped to the arena
  patrol:
    amplitude: 20             # [gutlab] aliens patrol by oscillating [code] this far
    period: 20                # [gutlab] seconds per oscillation
  attack_distance: 10         # [code] attack = close in to within 10
  defend_distance: [10, 20]   # [code] defend = keep 10-20 away
  follow_distance: 12         # [gutlab] dependent aliens keep this far behind the one they follow

formations:
  patrol_spacing: 9           # [code] rings of 3 at radius 9 i
  attack_spacing: 9           # [code] triangle rows i+1 agents, spacing 9, row gap 9 sin(2pi/3)
  defend: polygon             # [paper] regular polygon; "rows" = [code] rows of 2, odd rows offset
  defend_spacing: 15          # [code] defend spacing 15 (polygon side / rows spacing)
  attack_standoff: 9          # [gutlab] triangle apex this far from the target (r_e + r_a + 1)
  group_offset: 30            # [gutlab] sideways offset between sub-groups ([code]: "offset sideways")
  group_angle: 60             # [gutlab] degrees between sub-groups' approach directions in attack
  lead: 10                    # [gutlab] a formation's anchor runs this far ahead of its centroid
  defend_advance: 0           # [gutlab] defend holds its protective polygon where it is (brief
                              # §4: defend trades attack for defence); travelling toward the
                              # treasure is the patrol's. Was 0.5: defend also marched on.

navigation:
  clearance: 2                # [gutlab] extra margin kept from obstacle edges
  replan_every: 10            # [gutlab] steps between re-planning a blocked route

physics:
  substeps: 4                 # [gutlab] pymunk steps per world step; bounds contact overlap
  iterations: 10              # [gutlab] pymunk solver iterations (pymunk's default)
  collision_slop: 0.1         # [gutlab] allowed contact overlap (pymunk's default)

decisions:
  redecide_every: 0           # [code] 0 = only when the perceived alien set changes
  alien_redecide_every: 50    # [gutlab] aliens also re-pick every 5 s (0 = only on change)

obstacles: []                 # [§7] E1 has none
