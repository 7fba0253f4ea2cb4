# A simulator's answer to one EvaluationRequest.

std_msgs/Header header              # stamp: when the result was sent
string run_id                       # EvaluationRequest.run_id, echoed
uint64 request_id                   # EvaluationRequest.request_id, echoed
string simulator_id                 # the simulator that did the work
GenomeEvaluation[] evaluations      # one a genome of the request
