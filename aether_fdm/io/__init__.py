"""The edges: files, scenarios, figures and the command-line tools.

``files`` (the reader of user-named files, atomic writes, output folders), ``scenario``
(scenario TOML files with units, their schema and ranges), ``figures`` (every figure the
commands draw) and ``cli`` (options, errors as one line, the printed summaries).
"""
