# GUT for pursuit (brief §2): solve the scenario's two-level tree every decide_every steps and
# execute the most probable path (formation, then approach toward its slots).
name: pursuit_gut
profile: pursuit
rule: map      # map | sample | first_nonzero
