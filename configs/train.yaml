# Training of our DDPG + HER (reference, section 4.2.4).
#   python -m experiments.train task=local                  # the low-level skill (short hops)
#   python -m experiments.train task=flat                   # whole maze, one policy (flat baseline)
#   python -m experiments.train task=local rl=ddpg_reference   # the reference's HER ("next", k=1)
#   python -m experiments.train task=local task.budget.n_epochs=40 seed=1
#   python -m experiments.train task=local resume=outputs/train/local-ddpg-s0/<time>-<pid>/checkpoints/last.pt
# Curves of a run: python -m experiments.report_training outputs/train/local-ddpg-s0/<time>-<pid>
defaults:
  - task: local          # configs/task/: local (LabyrinthLocal-v0 hops), flat (Labyrinth-v0)
  - rl: ddpg             # configs/rl/: network sizes, learning rates, exploration, replay, HER
  - _self_

seed: 0                  # seeds the envs, the agent (networks, noise) and the replay sampling
num_threads: 1           # torch CPU threads while training (1 is fastest for these small nets)
progress: true           # tqdm progress bar over cycles
final_eval_episodes: 200 # deterministic episodes of the best policy after training (result.json)
resume: null             # a run's checkpoints/last.pt: continue that run where it stopped
init: null               # a policy (.pt) whose networks and normalisers start the run (fine-tuning)
export: null             # a .pt path: also write a small copy of the best policy there (+ .json)

hydra:
  run:                   # <task>-<rl>-s<seed>/<time>-<pid>: two runs never share a folder
    dir: outputs/train/${lab.run_name:}/${now:%Y-%m-%d_%H-%M-%S}-${lab.unique:}
  sweep:
    dir: multirun/train/${now:%Y-%m-%d_%H-%M-%S}-${lab.unique:}
    subdir: ${hydra.job.num}-${lab.run_name:}
  callbacks:
    record_failure:      # a run that raises leaves error.txt for experiments.report
      _target_: experiments.callbacks.RecordFailure
    check_launcher:      # a sweep on a launcher whose plugin is missing: the pip command
      _target_: experiments.callbacks.CheckLauncher
    sweep_progress:      # "job 17 of 135" as sweep jobs start and end
      _target_: experiments.callbacks.SweepProgress
  job:
    chdir: false
