"""How the library tells you things: the ``shiv`` logger and :class:`ShivWarning`.

Every module logs to a child of the logger named ``"shiv"`` (``shiv.learner``,
``shiv.selectors.random_query``, ...): one line per iteration, what a run reused or resumed,
a D of one action class. A library only logs; to see the lines in a loop of your own::

    import logging
    logging.basicConfig(level=logging.INFO)            # everything, or only shiv's:
    logging.getLogger("shiv").setLevel(logging.INFO)

What changes a result, or what you should not rely on without knowing, is a
:class:`ShivWarning` instead, which Python shows by default: the matched random control
asking fewer states than it matches (an episode that ended early), a bandwidth grid search
whose loss is flat (its choice then rests on the labels alone). ``shiv-run`` writes both into
the run's log.
"""

from __future__ import annotations

#: The name of the library's logger; every module's logger is a child of it.
LOGGER_NAME = "shiv"


class ShivWarning(UserWarning):
    """A notice that changes a result or its meaning (see the module docstring)."""
