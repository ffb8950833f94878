"""The experiments behind ``sihd reproduce``, ``sihd theory`` and ``sihd bench``.

Each is a package with the same parts: ``config`` (every input of a run),
``experiment`` (the computation; nothing written), ``text`` (text from
results; nothing computed) and ``outputs`` (the files, written through
:func:`sihd.io.output_directory`), and the same six names::

    Config                      every input of a run; Config.quick() a small one
    run(config) -> dict         the results (nothing written)
    report(results) -> str      the summary the command prints
    check_out(out, force)       refuse an output directory before any work
    write_outputs(results, out, force=False)   the output directory, atomically
    OUTPUT_FILES                the names of the files a run writes

Importing this package imports none of them.
"""
