# Statistics of one generation, published latched (TRANSIENT_LOCAL) by the evolver.
# Flat fields and parallel arrays, no nested types, so rqt_plot and recorders can use them.

std_msgs/Header header          # stamp: when the generation ended
string run_id                   # the evolution run
string strategy                 # reproduction strategy, e.g. "eneat" or "neat"
uint32 generation               # generation these statistics describe (0 is the first)
uint64 evaluations              # genome evaluations done in the run so far
float64 best_fitness            # best fitness in this generation
float64 mean_fitness            # mean fitness of this generation
float64 std_fitness             # standard deviation of fitness in this generation
float64 diversity               # population diversity (mean genetic distance)
uint32 species_count            # number of species
uint32[] species_ids            # per species (parallel arrays, species_count entries): id ...
uint32[] species_sizes          # ... number of members ...
float64[] species_best          # ... and best fitness
uint64 champion_key             # Genome.key of the best genome of the run so far
float64 champion_fitness        # its fitness
float64 evaluations_per_second  # evaluation throughput over this generation
float64 elapsed_s               # seconds since the run started (wall clock)
uint64 ignored_results          # results dropped so far (duplicate, stale, unknown or foreign)
