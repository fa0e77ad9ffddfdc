# Explore 30 explorers vs 20 aliens, no obstacles: an E1 ratio and an E2 ratio (brief §7).
defaults:
  - explore_base
  - _self_

name: explore_30v20
explorers:
  count: 30                   # [§7]
aliens:
  count: 20                   # [§7]
