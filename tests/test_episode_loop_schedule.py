"""Schedule.due's scalar path (the Episode loop's) answers as its elementwise path does."""

import itertools

import numpy as np

from gutlab.schedule import NEVER, Schedule


def test_scalar_due_equals_the_elementwise_rule():
    ages = (0, 1, 2, 3, 5, 9, NEVER)
    for every, throttle in itertools.product((0, 1, 3), (0, 1, 2, 4)):
        rule = Schedule(every=every, throttle=throttle)
        for age, changed, urgent in itertools.product(ages, (False, True), (False, True)):
            scalar = rule.due(age, changed, urgent)
            elementwise = rule.due(np.array([age]), np.array([changed]), np.array([urgent]))
            assert type(scalar) is bool
            assert scalar == bool(elementwise[0]), (every, throttle, age, changed, urgent)
