# Parallel sweeps on this machine: Hydra's joblib launcher (loky worker processes).
#   python -m experiments.run -m hydra/launcher=local controller=pid,mpc seed=0,1
# Each run is single-threaded PyBullet, so one job per core is the right width.
defaults:
  - joblib
  - _self_

n_jobs: 2            # concurrent runs; -1 = every core
backend: loky        # separate processes: PyBullet clients are not thread-safe
