# The grids magrid knows by name.  Each is a Grid2Op dataset (the small versions shipped inside the
# grid2op package: `grid2op.make(name, test=True)`), cut into episodes and split into training and
# evaluation episodes.  Any Grid2Op dataset directory given as a path works too (see docs/grids.md,
# "Datasets given as paths"): its time series sorted, the last fifth evaluates and the rest trains.
#
# Voltage bands are per grid (PAPER-NOTES item 6): the generators' voltage setpoints differ between
# datasets, so a textbook 0.95-1.05 pu band flags every step on some of them.  The defaults below were
# calibrated with `python scripts/calibrate_voltage_bands.py --env NAME --target T` (T = 3, or 8 where
# ties in the voltages need it) so that the do-nothing agent's voltage-violation rate over all shipped
# episodes is a few percent; the README
# lists the rates they give.

safety:
  a_v: 0.9   # weight of C_v in the cost C = a_v C_v + a_l C_l (paper, implementation details)
  a_l: 0.1   # weight of C_l

# The fast greedy expert (magrid/grid/screening.py, docs/agents.md): in danger, rank every legal
# configuration by its DC-estimated max loading, simulate the `top` first (`top_unsafe` while the best
# found still overloads a line), take the lowest simulated; with `stop_rho` set, stop at the first below
# it (Maze-RL's rule; off: it changes decisions and the budget is met without it).  `greedy-exhaustive`
# simulates every legal configuration.
expert:
  top: 32
  top_unsafe: 128
  stop_rho: null

default_voltage_band: {low: 0.90, high: 1.10}   # a dataset path's band until one is calibrated

# A dataset path whose power network matches a named grid below (same substations, elements and element
# names) gets that grid's action sets, band, danger threshold and reward settings, with its own time
# series.  An unknown network gets, on first use, reduced action sets and a calibrated band built from
# its training split and cached under $MAGRID_CACHE (default ~/.cache/magrid) by fingerprint
# (docs/grids.md, "Datasets given as paths").  `magrid actions build` / `magrid calibrate` rebuild them.
dataset_builds:
  states: 3            # stressed training states every candidate of a large substation is simulated in
  keep_all_below: 128  # substations with at most this many configurations keep them all
  max_configs: 64      # what a larger substation keeps (the shipped sets' settings)
  workers: 2           # processes simulating candidates
  min_gap: 48          # steps between two stressed states of one time series
  chronics: 8          # training time series played by do-nothing (evenly spaced over the sorted names)
  seeds: 2             # seeds per time series
  target: 3.0          # the band's do-nothing voltage-violation rate on the training split, percent
  reconnect_episodes: 8  # training episodes (at least) safe mode's reconnection and do-nothing play: does
                         # reconnecting lines out of danger help this network survive? (GridConfig.reconnect)

grids:
  ieee14:
    dataset: l2rpn_case14_sandbox
    description: IEEE 14-bus sandbox (L2RPN 2020 case14), for quick checks and tests
    voltage_band: {low: 1.001, high: 1.101}   # do-nothing: 1.4 % of steps out of band
    splits:
      train:
        - {chronic: "0000"}
        - {chronic: "0001"}
      eval:
        - {chronic: "0002"}

  ieee36:
    dataset: l2rpn_wcci_2020
    description: >-
      The paper's 36-bus grid (L2RPN WCCI 2020).  The shipped data is one 10-day time series; it is cut
      into 864-step (3-day) episodes by start offset.  Days 1-6 train, days 7-10 evaluate.
    episode_length: 864
    voltage_band: {low: 1.043, high: 1.081}   # do-nothing: 1.5 % of steps out of band
    splits:
      train:
        - {chronic: Scenario_april_000, start: 0}
        - {chronic: Scenario_april_000, start: 144}
        - {chronic: Scenario_april_000, start: 288}
        - {chronic: Scenario_april_000, start: 432}
        - {chronic: Scenario_april_000, start: 576}
        - {chronic: Scenario_april_000, start: 720}
        - {chronic: Scenario_april_000, start: 864}
      eval:
        - {chronic: Scenario_april_000, start: 1728}
        - {chronic: Scenario_april_000, start: 1872}
        - {chronic: Scenario_april_000, start: 2014}

  ieee36-neurips:
    dataset: l2rpn_neurips_2020_track1
    description: >-
      The same 36-bus grid as shipped for L2RPN NeurIPS 2020 track 1 (with its opponent): two 864-step
      time series, February trains and August evaluates.
    episode_length: 864
    action_sets: ieee36
    voltage_band: {low: 1.039, high: 1.081}   # do-nothing: 3.1 % of steps out of band
    splits:
      train:
        - {chronic: Scenario_february_dummy}
      eval:
        - {chronic: Scenario_august_dummy}

  ieee118:
    dataset: l2rpn_wcci_2022_dev
    description: >-
      The paper's 118-bus grid (L2RPN WCCI 2022, with its opponent and storage units).  The shipped
      data is a single 288-step day, so training and evaluation play the same day with disjoint seeds
      (opponent attacks and maintenance differ); bring the full dataset as a path for a real split.
    voltage_band: {low: 0.956, high: 1.050}   # do-nothing: 3.6 % of steps out of band
    # this grid runs hot (do-nothing's median max loading is 0.96), so "danger" starts higher here
    danger_rho: 0.99
    splits:
      train:
        - {chronic: "2050-02-14_0"}
      eval:
        - {chronic: "2050-02-14_0"}
