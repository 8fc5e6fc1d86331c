"""Default MJX constraint-solver settings per env: ``(iterations, ls_iterations)``.

Brax ships (4, 50). Measured on an H200 (DESIGN §3, 2026-12): at (2, 6) the hopper step ran
3.4x faster than at (4, 50), and over 256 envs x 1000 random-action steps no env went
non-finite and mean rewards matched the default's within 5%; at (1, 4) halfcheetah went
non-finite in 9 of 256 envs. Brax itself cuts Ant to (1, 4) under MJX; that is kept.
"""

SOLVER_DEFAULTS = {"hopper": (2, 6), "walker": (2, 6), "cheetah": (2, 6), "ant": (1, 4)}
