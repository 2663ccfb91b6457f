"""shiv: online learning from demonstration with DAgger and SHIV (Laskey et al., ICRA 2016)."""

from shiv.memory import prefer_small_pages

__version__ = "0.1.0"

prefer_small_pages()
