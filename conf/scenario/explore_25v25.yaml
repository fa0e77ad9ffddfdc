# Explore 25 explorers vs 25 aliens, no obstacles: an E1 ratio and an E2 ratio (brief §7).
defaults:
  - explore_base
  - _self_

name: explore_25v25
explorers:
  count: 25                   # [§7]
aliens:
  count: 25                   # [§7]
