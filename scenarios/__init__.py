"""The built-in corridor layouts of the paper, registered as ``corridorsb3.scenarios`` plugins."""
