"""The experiments behind ``sihd reproduce``, ``sihd theory`` and ``sihd bench``.

Each is a package with the same parts: ``config`` (every input of a run),
``experiment.run(config) -> results`` (the computation; nothing written),
``report`` (text from results; nothing computed) and ``outputs`` (the files,
written through :func:`sihd.io.output_directory`). Importing this package
imports none of them.
"""
