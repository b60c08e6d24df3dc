# Sweeps on a Ray cluster through Hydra's Ray launcher (one Ray task per run).
#   pip install hydra-ray-launcher      # not installed with this package (it pulls in Ray)
#   python -m experiments.run -m experiment=planners hydra/launcher=ray hydra.launcher.ray.init.address=auto
# The file spells out the plugin's own `ray` launcher config (same _target_ and fields), so it
# composes without the plugin; only launching needs it.
_target_: hydra_plugins.hydra_ray_launcher.ray_launcher.RayLauncher
ray:
  init:              # ray.init() arguments
    address: null    # null: start Ray on this machine; auto / ray://<head>:10001: join a cluster
  remote:            # @ray.remote options of each run
    num_cpus: 1
