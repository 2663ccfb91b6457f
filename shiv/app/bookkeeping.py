"""The config keys that are no parameter of an experiment, in one list that the config, the
run's fingerprint and results.csv's parameter columns share (it imports nothing, so any of
them can)."""

#: Config keys that are no parameter of the experiment, the one list (dotted; a trailing
#: "." covers a group): how a run is run, shown or stored (``output_dir`` ... ``sweep``;
#: ``cache_dir`` says where shared work is reused from, never what it is), who presses the
#: keys for a person and the window's screenshot (``supervisor.person`` ...), and what the
#: top-level keys already record (``domain.quick`` and ``scale.``: the sizes a scale picks
#: are the top-level ``iterations`` ...). The run's fingerprint leaves out the top-level
#: ones, results.csv's parameter columns all of them, and a person's run directory
#: (``supervisor=human``) the command-line overrides of any of them.
BOOKKEEPING = (
    "output_dir",
    "cache_dir",
    "progress",
    "pictures",
    "resume",
    "checkpoint_every_s",
    "sweep",
    "domain.quick",
    "scale.",
    "supervisor.screenshot",
    "supervisor.person",
    "supervisor.person_input",
    "supervisor.person_delay_s",
)
