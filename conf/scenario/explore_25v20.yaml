# Explore 25 explorers vs 20 aliens, no obstacles: an E2 ratio (brief §7).
defaults:
  - explore_base
  - _self_

name: explore_25v20
explorers:
  count: 25                   # [§7]
aliens:
  count: 20                   # [§7]
