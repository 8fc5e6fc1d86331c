"""Default MJX constraint-solver settings per env: ``(iterations, ls_iterations)``.

The models ship (4, 50) (ant: (1, 4)). Chosen from the table in
``experiments/results/bench/NOTES.md`` (H100, 256 envs x 1000 random-action steps): (2, 6) is
4.5-6x faster than (4, 50) with mean rewards within 3.5% and no non-finite state; (1, 4) is
about 2x faster again but puts walker's reward 111% off and sent cheetah non-finite. Hopper at
(1, 4) matched within noise, but a random hopper falls within ~22 steps, so that check is weak
and hopper stays at (2, 6) until a full-length SAC run compares them.
"""

SOLVER_DEFAULTS = {"hopper": (2, 6), "walker": (2, 6), "cheetah": (2, 6), "ant": (1, 4)}
