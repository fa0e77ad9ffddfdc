# gutlab's root config. Every command composes this file; pick groups and override values on
# the command line: `gutlab solve game=explore game.state.n=7 rule=sample seed=3`.
defaults:
  - game: explore
  - _self_

seed: 0          # every job makes one numpy Generator from this
rule: map        # how the team strategy is picked from the tree: map | sample | first_nonzero
solver: gambit   # equilibrium solver for mixed sub-games (saddle points are found first)
