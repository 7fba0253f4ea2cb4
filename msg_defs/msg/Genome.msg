# A NEAT genome, column for column the data format of eneat_ros.neat.genome.Genome.to_dict().
# Node ids follow neat-python: inputs are -1..-num_inputs and carry no genes, outputs are
# 0..num_outputs-1, hidden nodes are num_outputs and up. A node's value is
#   activation(bias + response * sum(weight * value(src)))
# over its enabled incoming connections, summed in float64 in the order the connections appear
# here (ascending innovation number), starting from 0.0. The network is feed-forward.

uint64 key                  # genome id, unique within a run
uint32 num_inputs           # number of network inputs (Walker2d-v5: 17 observations)
uint32 num_outputs          # number of network outputs (Walker2d-v5: 6 joint torques)

# Node genes (outputs and hidden nodes), in ascending id order; all arrays have one entry a node.
int64[] node_ids
float64[] node_bias
float64[] node_response
string[] node_activation    # activation function name, e.g. "tanh", "clamped", "sigmoid"
string[] node_aggregation   # aggregation function name, e.g. "sum"

# Connection genes, in ascending innovation order; all arrays have one entry a connection.
uint64[] conn_innovation
int64[] conn_in             # source node id
int64[] conn_out            # destination node id
float64[] conn_weight
bool[] conn_enabled

float64 fitness             # fitness of this genome, NaN when unknown (not yet evaluated)
