"""Physics: the laws both models share, each written once.

``atmosphere`` (US Standard Atmosphere 1976), ``aerodynamics`` (lift, the drag polar, stall,
turns, propeller and electrical power), ``battery`` (the store, its converters, a pack of
cells and the ledger), ``solar`` (the half-sine day or the sun's geometry, panel incidence)
and ``geodesy`` (the local frame and geodetic coordinates). Nothing here imports from the
rest of the package.
"""
