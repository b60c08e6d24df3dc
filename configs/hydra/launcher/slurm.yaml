# Sweeps on a Slurm cluster through Hydra's submitit launcher (one sbatch array per sweep).
#   python -m experiments.run -m experiment=planners hydra/launcher=slurm hydra.launcher.partition=cpu
# Needs hydra-submitit-launcher (installed with this package) and `sbatch` on the PATH.
defaults:
  - submitit_slurm
  - _self_

timeout_min: 30      # minutes per run; a run of the built-in sweeps takes seconds
cpus_per_task: 1     # PyBullet steps on one core
mem_gb: 2
partition: null      # your cluster's CPU partition
array_parallelism: 64
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
