# Explore 20 explorers vs 30 aliens, no obstacles: an E1 ratio and an E2 ratio (brief §7).
defaults:
  - explore_base
  - _self_

name: explore_20v30
explorers:
  count: 20                   # [§7]
aliens:
  count: 30                   # [§7]
