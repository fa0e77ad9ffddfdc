# Greedy/QMIX (PC), brief §6: partial communication (sensing-graph subgroups). Each subgroup
# computes a win rate from the numbers of explorers and aliens it observes, attacks or defends
# greedily, and always goes for the lowest-HP alien it sees (QMIX's decision part). It solves
# no tree: `game` is unused and `rule` is kept only so every method file has the same keys.
name: qmix_pc
communication: partial
decision: greedy
game: explore
rule: map
replan_every: 10   # re-decide when the perceived set changes, at most once per 10 steps
win_threshold: 0.5 # [gutlab] attack when explorers / (explorers + aliens) seen reaches this:
                   # the even-odds point (brief §6 gives the rule, not the number)
