"""Scenario files shipped with the package (``aether_fdm.io.scenario.load_scenario(name)``)."""
