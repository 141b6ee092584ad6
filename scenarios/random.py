"""Random networks: every episode flies a network drawn from the paper's building blocks (``--scenario random``).

The generator and its parameters are :mod:`corridorsb3.sim.generator`'s; this plugin registers them under a name,
with the generalist's training recipes beside it, as any other layout is registered.
"""

from corridorsb3.sim import generator


class RandomNetworks(generator.RandomNetworks):
    __doc__ = generator.RandomNetworks.__doc__
    recipes = {"paper": "recipes/random.yaml", "authors-code": "recipes/random.authors-code.yaml"}


__all__ = ["RandomNetworks"]
