# gutlab's root config. Every command composes this file; pick groups and override values on
# the command line: `gutlab run scenario=explore_20v30 method=gut_pc seed=3 trials=5`,
# `gutlab solve game=explore game.state.n=7 rule=sample`.
# This is the one trusted file: it configures Hydra. Every other config file (game, scenario,
# method, experiment; here or under --config-dir) is data and is checked before Hydra reads it
# (gutlab/config_guard.py).
defaults:
  - game: explore_fitted     # the GUT tree: explore.yaml fitted to the Explore world by
                             # `gutlab fit` (results/fit/explore/); a scenario may pick its
                             # own (the Robotarium's), a method an ablation's (gut_fc_brief)
  - scenario: explore_25v25  # the world
  - method: gut_fc           # how the explorers decide
  - _self_
  - experiment: null         # a sweep preset (conf/experiment/): -m experiment=interaction
  - override hydra/sweeper: gutlab   # sweeps experiment presets, checks jobs before any runs

seed: 0          # every job makes one numpy Generator from this (episode i of a run: seed + i)
trials: ${oc.select:experiment.trials,1}  # episodes per `gutlab run` job (seeds seed ..
                 # seed + trials - 1); in a sweep preset, the seeds 0 .. trials - 1
rule: map        # `gutlab solve`: how the team strategy is picked (map | sample | first_nonzero);
                 # episodes use their method's rule (method.rule=sample)
solver: gambit   # equilibrium solver for mixed sub-games (saddle points are found first)
frames: 6        # `gutlab render`: frames in the PNG grid
experiment_name: ${oc.select:experiment.name,null}  # the preset's name; recorded in every row

hydra:
  run:  # one directory per job under results/runs/ (ignored by git); the suffix keeps two runs
        # started in the same second apart
    dir: results/runs/run/${now:%Y-%m-%d_%H-%M-%S}_${hydra:runtime.choices.scenario}_${hydra:runtime.choices.method}_seed${seed}_${gutlab_run_id:}
  sweep:  # a preset's rows go to results/runs/<name>/<path>; other sweeps to a dated folder
    dir: results/runs/${oc.select:experiment.name,multirun/${now:%Y-%m-%d_%H-%M-%S}_${gutlab_run_id:}}
  job:
    chdir: false
