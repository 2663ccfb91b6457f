"""shiv: online learning from demonstration with DAgger and SHIV (Laskey et al., ICRA 2016)."""

__version__ = "0.1.0"
