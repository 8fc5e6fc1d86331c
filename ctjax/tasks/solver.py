"""Physics settings without JAX: the MJX implementations ``physics.impl`` names
(:mod:`ctjax.tasks.physics`), and the default constraint-solver settings per env,
``(iterations, ls_iterations)``.

The models ship (4, 50) (ant: (1, 4)). Chosen from ``experiments/results/solver/`` (256 envs x
1000 random-action steps per setting, and SAC policies trained at (1, 4) and (2, 6) evaluated
under the model's own setting): (2, 6) is 4.5-6x faster than (4, 50) with mean rewards within
3.5% and no non-finite state; (1, 4) is about 2x faster again but puts walker's reward far off
and sent cheetah non-finite, and hopper policies trained at (1, 4) returned less under (4, 50)
than those trained at (2, 6).
"""

IMPLS = ("auto", "jax", "warp")

SOLVER_DEFAULTS = {"hopper": (2, 6), "walker": (2, 6), "cheetah": (2, 6), "ant": (1, 4),
                   # Gymnasium's models as they ship (MuJoCo's defaults: none of the XMLs sets
                   # them). Kept, since fidelity is the family's point: (2, 6) is 6-12x faster
                   # on the GPU with random-policy rewards within 1.1%, but its largest
                   # one-step error against Gymnasium is 2-320x the model's own
                   # (experiments/results/gym-fidelity/).
                   "gym/hopper": (100, 50), "gym/walker": (100, 50), "gym/cheetah": (100, 50),
                   "gym/ant": (100, 50)}
