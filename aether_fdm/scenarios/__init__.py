"""Scenario files shipped with the package (``aether_fdm.scenario.load_scenario(name)``)."""
