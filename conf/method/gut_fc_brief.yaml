# GUT (FC) on the brief's coefficients: the E1 ablation of the fitted game (issue 13). Full
# communication as gut_fc, but the tree is conf/game/explore.yaml, the paper's forms with the
# neutral coefficients (1) where the paper gives none, instead of the fitted explore_fitted.
defaults:
  - override /game@_global_.game: explore
  - _self_

name: gut_fc
communication: full
decision: gut
game: explore          # the tree when none is composed; the defaults above pick it for a job
rule: map          # how the executed path is picked from the tree: map | sample | first_nonzero
replan_every: 10   # re-decide when the perceived set changes, at most once per 10 steps
