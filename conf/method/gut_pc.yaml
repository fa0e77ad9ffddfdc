# GUT (PC), brief §6: partial communication. An explorer shares only with those it senses, so
# the deciding subgroups are the connected components of the sensing graph; each subgroup runs
# one GUT on the union of its members' perceptions, consistent within the subgroup.
name: gut_pc
communication: partial
decision: gut
game: explore_fitted   # the tree when none is composed (Python callers); a job plays the config's game
rule: map          # how the executed path is picked from the tree: map | sample | first_nonzero
replan_every: 10   # re-decide when the perceived set changes, at most once per 10 steps
