"""The reproduction layer's calls for library users: what the package ``shiv`` exposes from the
layers above the library (``shiv.compare``, :mod:`shiv.experiments.api.comparison`).

A room of its own above the pipeline (``tests/test_structure.py``'s layers): each call here
composes the library, the application's row schema and builders, the measures and the figure
kinds in one process, and nothing below imports it. The package's facade, ``shiv/__init__``,
loads it on first use.
"""
