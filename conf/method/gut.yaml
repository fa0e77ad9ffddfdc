# GUT on the Robotarium (brief §3, §8): solve the scenario's two-level tree (level 1 attack /
# defend, level 2 manoeuvre or formation) and execute the path picked by `rule`.
name: gut
profile: robotarium
rule: map      # the most probable root-to-leaf path (brief §3): map | sample | first_nonzero
