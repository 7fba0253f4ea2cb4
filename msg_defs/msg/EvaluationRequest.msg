# Work from the evolver to one simulator: evaluate these genomes, one episode per seed.

std_msgs/Header header      # stamp: when the request was sent
string run_id               # the evolution run this work belongs to; results must echo it
uint32 generation           # generation of the genomes (0 is the initial population)
uint64 request_id           # unique within the run; the result echoes it
string simulator_id         # the simulator that should do this work (empty: any)
EpisodeSettings episode     # how to run each episode
Genome[] genomes            # the genomes to evaluate
uint64[] episode_seeds      # one episode seed a genome (same order as genomes)
float64 deadline_s          # seconds after header.stamp after which the evolver re-assigns the work
