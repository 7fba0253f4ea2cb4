# The outcome of evaluating one genome.

uint64 genome_key           # Genome.key of the evaluated genome
float64 fitness             # fitness under EpisodeSettings.reward
float64 gym_return          # undiscounted sum of the gymnasium environment's own reward
float64 distance            # forward distance travelled by the torso, in metres (x axis)
uint32 steps                # agent steps the episode lasted
float64[] behaviour         # behaviour descriptor (for novelty / diversity measures)
string error                # empty when the evaluation succeeded, else why it failed
