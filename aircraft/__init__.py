"""JSBSim aircraft of the project, installed as package data ``aether_fdm.aircraft``.

JSBSim loads ``<root>/aircraft/<name>/<name>.xml`` with its ``Engines/`` and ``Systems/``;
``aether_fdm.sixdof.jsbsim_model.aircraft_root()`` finds <root> in an installation or a checkout.
"""
