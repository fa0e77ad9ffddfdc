# Reference policy (issue 11): at every decision, a uniformly random strategy at every level of
# the scenario's game (drawn from the job's generator), executed like a GUT path; the whole team
# decides together. The level any method that reasons must beat. Every domain.
name: random_posture
profile: any
