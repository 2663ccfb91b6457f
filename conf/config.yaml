# shiv-run: one run of online learning from demonstration (DAgger or SHIV, paper Sec. V).
# Choose a piece per group from the command line, e.g.
#   shiv-run domain=driving method=shiv scale=quick seed=3
defaults:
  - run_schema
  - policy: kernel_ridge
  - domain: needle
  - method: shiv
  - scale: paper
  - _self_
  - sweep: none           # after _self_: a sweep's hydra.sweep.dir and settings win
  - supervisor: scripted  # after _self_: supervisor=human's fixed run directory wins

seed: 0

hydra:
  run:
    # Named after the config (its fingerprint's first 8 characters), not the time: the
    # same command finds the run it interrupted there and resumes it.
    dir: outputs/runs/${domain.name}/${method.name}/seed${seed}-${shiv_run_id:}
  sweep:
    # An ad-hoc sweep (shiv-run -m method=dagger,shiv 'seed=range(0,3)' ...): a folder per
    # method and seed, as the paper sweeps; the job's other overrides (swept or shared) name
    # a folder below it, so no two jobs share one: shiv/seed0/method.sigma=2,scale=quick.
    # When it ends, sweep_summary.csv (and the console) give the final cost and the states
    # labelled per swept value, mean and standard error over the seeds.
    dir: outputs/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${method.name}/seed${seed}/${hydra.job.override_dirname}
  callbacks:
    failed_jobs:  # first here, so last when a sweep ends: its failed jobs, one line each
      _target_: shiv.app.job_failures.FailedJobs
    nothing_to_compare:  # after the summary: a D0 policy that already matches the supervisor
      _target_: shiv.experiments.pipeline.sweep_notes.NothingToCompare
    new_folders:  # so that a refused config leaves no folder behind
      _target_: shiv.app.leftovers.RecordNewFolders
    sweep_summary:
      _target_: shiv.experiments.pipeline.callbacks.SweepSummary
  job:
    name: shiv-run  # the log file's name, whatever module holds the entry point
    chdir: false
    config:
      override_dirname:
        exclude_keys: [method, seed, cache_dir]  # method and seed: already in the path; cache_dir: no part of a result
  help:
    app_name: shiv-run
    template: |-
      shiv-run: online learning from demonstration with DAgger and SHIV (Laskey et al.,
      ICRA 2016). One run fits a policy on the demonstrations D0, then for each iteration
      rolls it out, asks the supervisor about the states the query selector calls risky,
      and refits; it writes results.csv (one row per iteration) and pictures to its run
      directory. Defaults are the paper's settings; docs/domains.md says where and why we depart.

      Usage: shiv-run [group=option ...] [key=value ...]      one run
             shiv-run -m key=a,b seed='range(0,5)' ...        a sweep (multirun)

      == Config groups ==
      domain   ${shiv_options:domain}   (default: needle)
               the task and its paper parameters
      method   ${shiv_options:method}   (default: shiv)
               the query selector; random: the control, give method.rate, method.counts or
               method.match_dir; method.budget=b: ask about the share b of each roll-out
      policy   ${shiv_options:policy}   (each domain picks its own)
      scale    ${shiv_options:scale}   (default: paper)
               quick: seconds, for smoke tests; long: driving past 10^5 states
      supervisor  scripted (default) | human           who labels the flagged states: a program,
               or you in a window (driving and grasping only: the needle stays scripted;
               needs pip install -e '.[human]'); demonstrator=human: you also give D0
      sweep    ${shiv_options:sweep}
               a paper artifact, with -m (default: none); budget: every selector against
               random at equal budgets, on any domain (yours: --config-dir DIR domain=NAME)
      hydra/launcher   basic | joblib | ray | submitit_local | submitit_slurm   (with -m)

      Examples:
        shiv-run domain=driving method=shiv
        shiv-run domain=grasping method=dagger scale=quick seed=5000
        shiv-run domain=needle method.eps=quantile:0.9
        shiv-run domain=driving method=shiv supervisor=human scale=quick   (you label)
        shiv-run -m sweep=fig5_needle hydra/launcher=joblib

      The composed config (override any key, e.g. method.sigma=4):

      $CONFIG
