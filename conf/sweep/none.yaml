# No sweep: a single run (or whatever -m overrides say).
