# How to run one evaluation episode: enough to reproduce a rollout in a plain gymnasium loop.

string env_id                     # gymnasium environment id, e.g. "Walker2d-v5"
uint32 max_steps                  # episode length limit, in agent steps (after frame skip)
uint32 frame_skip                 # MuJoCo physics steps per agent step
bool terminate_when_unhealthy     # end the episode when the walker falls (gymnasium semantics)
float64 reset_noise_scale         # scale of the uniform noise added to the initial state
string reward                     # reward function name, e.g. "gym" or "independent_leg"
string[] reward_param_names       # the reward's parameters: names ...
float64[] reward_param_values     # ... and values, one a name
