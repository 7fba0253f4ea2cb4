# NC-eNEAT: the paper's tuned configuration ("new configuration", section 4.1) with the
# elitist (mu + lambda) eNEAT reproduction. A ROS 2 parameter file: `eneat train --config`
# reads it, and so does `ros2 run eneat_ros evolver --ros-args --params-file`.
# Keys not listed take the defaults of `eneat_ros.neat.config.NeatConfig` (neat-python's) and
# `eneat_ros.sim.config.EpisodeConfig`; `eneat config --help` lists every key.
evolver:
  ros__parameters:
    strategy: eneat
    population_size: 200              # the paper: <100 inadequate, >200 no gain
    offspring_fraction: 1.0           # lambda = mu
    initial_connection_fraction: 0.5  # "half of all the possible connections, randomly scattered"
    # Structural mutation "about 0.02" for nodes; "low" for connections. The paper gives no
    # connection number: 0.05 keeps it an order of magnitude under neat-python's 0.5, as the
    # nodes are, and above the node rates since a connection change is the smaller step.
    node_add_prob: 0.02
    node_delete_prob: 0.02
    conn_add_prob: 0.05
    conn_delete_prob: 0.05
    activation_default: clamped       # "the clamped function ... was a winning choice"
    activation_options: [clamped]
    activation_mutate_rate: 0.0
    # The paper gives no compatibility threshold but insists on several species. neat-python's
    # 3.0 puts every initial Walker2d genome (17x6 inputs/outputs, half connected, N(0,1)
    # weights) into one species: their distances are 1.4 to 2.3. 1.8 starts with ~14 species.
    compatibility_threshold: 1.8
    max_stagnation: 20                # Th_s
    species_elitism: 2                # the minimum number of species kept (no number given)
    tournament_fraction: 0.1          # e%
    tournament_min_size: 2
    selection_fraction: 0.5           # T%
    offspring_buffer_generations: 1   # b = 1: plain mu + lambda
    # Episode (section 4.2): at most 5000 control steps, frame skip 4, Independent Leg reward.
    max_steps: 5000
    frame_skip: 4
    reward: independent_leg
