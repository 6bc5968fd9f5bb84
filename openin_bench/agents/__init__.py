"""Agents: the protocol, reference agents and the registry."""
