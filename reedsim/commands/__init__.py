"""CLI subcommands, one module each, discovered by :mod:`reedsim.cli`.

Each module defines ``NAME`` (the subcommand), ``HELP`` (one line),
``add_arguments(parser)`` and ``run(args) -> int``.
"""
