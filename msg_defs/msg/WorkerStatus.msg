# A simulator's heartbeat: who it is and how much work it can take.

std_msgs/Header header      # stamp: when the heartbeat was sent
string simulator_id         # unique name of the simulator (e.g. "<host>-<pid>")
uint32 slots                # genomes it can evaluate at once
uint32 free_slots           # of those, how many are idle now
uint64 evaluated            # genomes evaluated since the simulator started
float64 steps_per_second    # recent simulation throughput, agent steps per second
uint32 threads              # worker threads in use
