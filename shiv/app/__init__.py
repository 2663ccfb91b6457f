"""The Hydra application around the library: ``shiv-run``'s entry point (:mod:`.main`), the
config schemas and their validation (:mod:`.config`), the ``run(cfg)`` builders
(:mod:`.run`), run identity and resume (:mod:`.run_identity`), a run's results
(:mod:`.results`) and the query-selection experiment of Fig. 6 (:mod:`.query_selection`).

Nothing in the library (``shiv.learner``, ``shiv.rounds``, ``shiv.selectors``, ...) imports
from here.
"""
