"""Walker2d rollouts: the reference gymnasium loop (rollout.py), the batched evaluator
(batch.py), rewards (rewards.py), episode settings (config.py) and seeds (seeds.py).
Knows MuJoCo and gymnasium, nothing of ROS."""
