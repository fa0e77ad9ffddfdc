# Greedy baseline of the Robotarium experiments (brief §8): argmax_i W_i·HP_i over the four
# composite strategies, W the level-1 row sum and HP the level-2 row sum of the scenario's
# game tree ([code] greedy reward), i.e. a one-level GUT. It reads the tree's payoffs but
# solves no game.
name: greedy
profile: robotarium
