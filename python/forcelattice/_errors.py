"""The exceptions of forcelattice (raised by the native module, see _forcelattice)."""


class ForcelatticeError(Exception):
    """Base class of every forcelattice error."""


class ScenarioError(ForcelatticeError, ValueError):
    """A bad scenario, override, shard or merge; the message names the key, as the CLI's does."""


class FileError(ForcelatticeError, OSError):
    """A file that cannot be read or written, or an output directory that is taken."""


class RunError(ForcelatticeError, RuntimeError):
    """A propagation that failed (a tensile contact under tension = "forbid", a force that overflowed)."""
