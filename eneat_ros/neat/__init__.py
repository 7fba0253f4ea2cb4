"""NEAT and eNEAT as a plain library (numpy only): genomes, evolution, networks, checkpoints."""
