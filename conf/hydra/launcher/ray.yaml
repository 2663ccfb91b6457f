# hydra/launcher=ray: the hydra-ray-launcher plugin (pip install -e ".[ray]") on a Ray instance
# started on this machine, unless told otherwise. This file shadows the plugin's own `ray`
# option (Hydra merges it into the plugin's schema, with a deprecation warning) because the
# plugin's default, `address: null`, joins whatever RAY_ADDRESS or a stale /tmp/ray session
# points at. To use a running cluster, give its address and let the cluster size its object
# store (Ray refuses object_store_memory when it connects to an existing cluster):
#   hydra.launcher.ray.init.address=auto                 (on the head node)
#   hydra.launcher.ray.init.address=ray://<head>:10001   (anywhere, through Ray Client)
#   hydra.launcher.ray.init.object_store_memory=null     (with either of the two)
_target_: hydra_plugins.hydra_ray_launcher.ray_launcher.RayLauncher
ray:
  init:
    address: local
    include_dashboard: false
    object_store_memory: 78643200  # 75 MiB, the plugin's own choice for a local instance
  remote: {}
