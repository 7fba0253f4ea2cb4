# CC-eNEAT: neat-python's canonical example configuration ("canonical configuration", the
# paper's [38]) with the elitist (mu + lambda) eNEAT reproduction. A ROS 2 parameter file.
# The population size and the episode are the experiment's (section 4.1 and 4.2), shared by
# all three algorithms so that they are compared on the same task and budget; everything else
# is neat-python's example value (and NeatConfig's defaults).
evolver:
  ros__parameters:
    strategy: eneat
    population_size: 200
    offspring_fraction: 1.0
    initial_connection_fraction: 1.0  # neat-python: initial_connection = full
    node_add_prob: 0.2
    node_delete_prob: 0.2
    conn_add_prob: 0.5
    conn_delete_prob: 0.5
    activation_default: sigmoid       # neat-python's example; note: outputs in [0, 1] only
    activation_options: [sigmoid]
    activation_mutate_rate: 0.0
    survival_threshold: 0.2
    elitism: 2
    max_stagnation: 20
    species_elitism: 2
    tournament_fraction: 0.1
    tournament_min_size: 2
    selection_fraction: 0.5
    offspring_buffer_generations: 1
    max_steps: 5000
    frame_skip: 4
    reward: independent_leg
