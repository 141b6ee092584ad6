"""Random networks: every episode flies a network drawn from the paper's building blocks (``--scenario random``).

The generator and its parameters are :mod:`corridorsb3.sim.generator`'s; this plugin registers them under a name,
as any other layout is registered.
"""

from corridorsb3.sim.generator import RandomNetworks

__all__ = ["RandomNetworks"]
