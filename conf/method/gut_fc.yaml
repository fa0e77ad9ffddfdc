# GUT (FC), brief §6: full communication (complete graph). The whole team runs one GUT on
# shared information, the union of every explorer's perception (collective rationality).
name: gut_fc
communication: full
decision: gut
game: explore_fitted   # the tree when none is composed (Python callers); a job plays the config's game
rule: map          # how the executed path is picked from the tree: map | sample | first_nonzero
replan_every: 10   # re-decide when the perceived set changes, at most once per 10 steps
