"""Analysis of runs: the paper's bounds and Lyapunov function, ablations, gain tuning."""
