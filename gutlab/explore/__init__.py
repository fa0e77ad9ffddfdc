"""The Explore domain (brief §2-7): explorers reach a treasure while aliens try to stop them.

The world side (scenario, world, team, behaviour, formations, partition, navigation, metrics,
episode) and the decision side (decide, methods, aliens, predictors) meet only in ``types``.
"""
