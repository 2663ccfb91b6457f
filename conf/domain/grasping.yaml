# @package _global_
# Grasping in clutter with a 4-DOF arm in pymunk (paper Sec. VI-A.2, Fig. 4).
# State (22): poses of the target and five obstacles, three joint angles, gripper closure.
# Control: end-effector velocity (vx, vy) in [-1, 1]^2 and close (>= 0.5 closes).
# Cost: objects knocked off + 10 x (target not grasped at the end).
defaults:
  - /schema/domain/domain@domain
  - /schema/env/grasping@domain.env
  - override /policy: kernel_ridge
  - _self_

domain:
  name: grasping
  env:
    _target_: shiv.domains.grasping.GraspingEnv
    max_steps: ${horizon}         # an episode also ends once the grasp has been held
    # Every other parameter is the constructor's default (shiv.domains.grasping.GraspingEnv):
    #   target_std 0.03         target position ~ N(nominal, (3 % of the table width)^2)
    #   speed 12.0              end-effector speed at |u| = 1 (table units per second)
    #   damping 0.05            velocity kept per second: table friction
    #   noise_std 0.2, noise_corr 0.85, hesitation_prob 0.03
    #                           demonstrator: smooth (AR(1)) velocity noise and occasional
    #                           hesitation
    #   wide_corridor true, push_while_closing true, close_ramp true, no_back_off false,
    #   stall_steps null        the demonstrator's rules: never backwards in a wide corridor
    #                           behind the target, pushing on while closing, closing by a
    #                           smooth ramp of where the target sits between the jaws, and
    #                           still backing off when the jaws closed on nothing; roll-outs
    #                           end at max_steps or the held grasp only. Source: calibration,
    #                           studies/grasping_demonstrator_calibration.py (SPEC's
    #                           pre-registered criterion, DAgger only, trials 5100-5119:
    #                           candidate smooth_no_noback, DAgger 0.495 -> 0.865 at iteration
    #                           10; today's first demonstrator, all five off: 0.405 -> 0.415)
    #   position_unit 4.0, joint_angle_unit 0.05
    #                           observation units KernelRidge's default gamma can learn from
  iterations: 10                  # a cap: learning stops once a roll-out costs 0 (the paper)
  stop_cost: 0.0
  horizon: 200
  demo_episodes: 1                # one demonstration
  demo_horizon: 200
  sigma: 6.0
  sigma_r: 5.0
  eps: median                     # the paper's text: the median training L2 error
  kernel:
    # Standardisation before every kernel is refitted on the current D (the authors' code);
    # scales are floored at 0.75 in feature units: the target's between-episode spread
    # (target_std 0.03 x table width 100 / position_unit 4), which one demonstration
    # cannot show.
    min_scale: 0.75
  # Each policy's cost: the mean over 10 evaluation episodes (targets and clutter of the
  # trial's distribution), since one grasp is a coin: SE / span 0.46 with 1, 0.21 with 5, 0.15
  # with 10 (DAgger, development seeds 5000-5003, docs/domains.md); short episodes never grasp.
  # Rule 2 of studies/evaluation_cuts.py found 9 within 5 % of 10's band (1.010x) on trials
  # 5200-5219, but under the first demonstrator; not yet re-measured under today's, so 10 stays.
  eval_episodes: 10
  quick:
    iterations: 2
    horizon: 200
    demo_episodes: 1
    demo_horizon: 200
