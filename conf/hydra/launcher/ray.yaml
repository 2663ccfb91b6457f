# hydra/launcher=ray: the hydra-ray-launcher plugin (pip install -e ".[ray]"), on a Ray
# instance started on this machine unless an address is given. This file shadows the
# plugin's own `ray` option (Hydra merges it into the plugin's schema), because the plugin's
# default `address: null` joins whatever RAY_ADDRESS or a stale /tmp/ray session points at.
#   a cluster, from its head node:  hydra.launcher.ray.init.address=auto
#   a cluster, from elsewhere:      hydra.launcher.ray.init.address=ray://<head>:10001
#   fewer cores locally:            +hydra.launcher.ray.init.num_cpus=1
_target_: hydra_plugins.hydra_ray_launcher.ray_launcher.RayLauncher
ray:
  init:
    address: local
    include_dashboard: false
  remote: {}
