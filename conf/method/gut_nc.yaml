# GUT (NC), brief §6: no communication (self-interest). Every explorer runs GUT alone on its
# own perception; nothing keeps targets or postures consistent across explorers.
name: gut_nc
communication: none
decision: gut
game: explore_fitted   # the tree when none is composed (Python callers); a job plays the config's game
rule: map          # how the executed path is picked from the tree: map | sample | first_nonzero
replan_every: 10   # re-decide when the perceived set changes, at most once per 10 steps
