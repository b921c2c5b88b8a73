# Sample `cluster:` section: run a sweep's workers as SLURM batch jobs through
# dask-jobqueue (install the `cluster` extra: pip install 'gridnoise[cluster]').
# Merge this section into a sweep config. The client (the process running
# `gridnoise run`) stays where it was started — typically a login node or a
# small job of its own — and writes the store itself: the compute nodes need
# no access to the store, only to the same Python environment. Jobs never see
# this section and the store's fingerprint ignores it: a store begun elsewhere
# (`--workers`, `--scheduler`) continues here, and the other way round.
cluster:
  kind: slurm              # slurm | pbs | sge | lsf | htcondor | oar | moab
  jobs: 4                  # batch jobs to keep (one cancelled or past its walltime is
                           # submitted again); or, instead of `jobs`, let the
  # adapt: {minimum_jobs: 0, maximum_jobs: 16}   # cluster grow and shrink with the queue
  # Every other key goes to dask_jobqueue.SLURMCluster (see its documentation):
  cores: 32                # cores per batch job; `processes` defaults to `cores`,
                           # i.e. one single-threaded worker per core
  memory: 64GB             # memory per batch job, shared by its workers
  walltime: "04:00:00"
  queue: normal            # SLURM partition (-p)
  account: my-project      # SLURM account (-A)
  job_extra_directives:    # extra #SBATCH lines
    - "--constraint=cpu"
  job_script_prologue:     # shell lines run before the workers start (sbatch passes
    - "source ~/venvs/gridnoise/bin/activate"   # the client's environment on as well)
  local_directory: "$TMPDIR"   # worker scratch space on the node
  log_directory: dask-logs     # batch job logs
  # interface: ib0         # network interface of the workers, if not the default
  # scheduler_options: {dashboard_address: ":8787"}
