"""The Robotarium profile: the official simulator's step, its checks and its control stack."""

from gutlab.robotarium.kinematics import StepErrors, count_errors, replay, step

__all__ = ["StepErrors", "count_errors", "replay", "step"]
