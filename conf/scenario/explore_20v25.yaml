# Explore 20 explorers vs 25 aliens, no obstacles: an E2 ratio (brief §7).
defaults:
  - explore_base
  - _self_

name: explore_20v25
explorers:
  count: 20                   # [§7]
aliens:
  count: 25                   # [§7]
