"""shiv: online learning from demonstration with DAgger and SHIV (Laskey et al., ICRA 2016).

Importing the library changes nothing global: the application's entry points (``shiv-run``,
the reproduction) apply :func:`shiv.app.memory.prefer_small_pages` themselves.
"""

__version__ = "0.1.0"
