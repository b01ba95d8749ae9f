"""Deterministic station optimisers: timing, mean, makespan (IPOPT, BONMIN, HiGHS, CP-SAT)."""
