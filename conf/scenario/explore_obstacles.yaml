# Explore with obstacles (brief §7 E2): 25 explorers vs 25 aliens, two mountains between the
# start (500, 400) and the treasure (500, 600), aliens using the greedy policy. The mountains'
# shapes and places are [gutlab] (the paper gives none): one sits on the straight route, the
# other beside it, leaving a narrow pass and open flanks, so routes must bend.
defaults:
  - explore_base
  - _self_

name: explore_obstacles
description: Explorers reach a treasure past two mountains while greedy aliens try to stop them
alien_policy: greedy          # [§7] aliens use Greedy/QMIX in the obstacle scenario
explorers:
  count: 25                   # [§7]
aliens:
  count: 25                   # [§7]
obstacles:                    # convex polygons, corners [x, y]
  - [[420, 470], [490, 460], [515, 500], [485, 540], [430, 530], [405, 500]]   # mountain 1
  - [[540, 480], [600, 470], [630, 510], [600, 545], [550, 535]]               # mountain 2
