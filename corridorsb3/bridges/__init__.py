"""Bridges to other simulators: the package's policies, observations and rules, flown by another engine."""
