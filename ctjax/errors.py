"""The errors a user meets: each is one line for the terminal, and the command line prints it,
exits 2 and writes nothing. Kept apart from the modules that raise them, so that the command
line can catch them before it imports JAX."""


class UserError(ValueError):
    """Bad input, or a run that cannot go on as asked."""


class ConfigError(UserError):
    """A setting that cannot make a run."""


class CheckpointError(UserError):
    """A checkpoint that cannot be resumed."""


class DeviceError(UserError):
    """A device count the members cannot be spread over."""


class PhysicsError(UserError):
    """A physics setting this machine cannot run."""
