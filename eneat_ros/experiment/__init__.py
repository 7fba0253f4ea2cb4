"""Experiments: every algorithm for every trial under one named budget, then the paper's
Table 1, Figure 4, the computational-effort comparison and a held-out check."""
