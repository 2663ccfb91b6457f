# @package _global_
# Driving simulator on HOG features (paper Sec. VI-A.1, Fig. 3, Fig. 6, Table I).
# A car at unit speed on a polygonal track steers -15, 0 or +15 degrees; leaving the road is a
# crash (counted, then the car is put back on the road). Cost: crashes in the roll-out.
defaults:
  - /schema/domain/domain@domain
  - /schema/env/driving@domain.env
  # The paper's policy: scikit-learn's LinearSVC, C = 0.01 (fast on the compact HOG below;
  # policy=gram_linear_svm solves a hinge-loss linear SVM in its dual on the Gram matrix).
  - override /policy: linear_svm
  - _self_

domain:
  name: driving
  env:
    _target_: shiv.domains.driving.DrivingEnv
    # Every other parameter is the constructor's default (shiv.domains.driving.DrivingEnv),
    # which is the paper's value or ours where the paper gives none:
    #   track_perimeter 600.0   one lap is about 600 frames
    #   heading_noise_deg 0.0   the paper's text: "a control input instantly changes the angle
    #                           at a unit speed": a noiseless car. > 0: an optional Gaussian
    #                           heading disturbance (degrees a frame)
    #   view car_north          what the 125x125 frame shows (car | car_north | track).
    #                           car_north (north up, car-centred, 30 units wide): DAgger-only
    #                           calibration on development tracks 5000-5019
    #                           (studies/driving_calibration.py); with the car view the D0
    #                           policy is already within ~3 crashes of the supervisor and
    #                           DAgger barely improves it, with the whole track in view DAgger
    #                           does not improve at all (table in the module docstring of
    #                           render.py)
    #   render_size 250         rendered, then cv2.pyrDown to 125x125
    #   hog_win_size 40, hog_block_size 8, hog_block_stride 8, hog_cell_size 8, hog_nbins 9,
    #   hog_win_stride 8        27,225 features (the paper: 27,926); the authors' code: win
    #                           32, block 16 -> 46,656 features
    #   hog_compact true        each distinct block once, x sqrt(windows holding it): exact
    #                           inner products of the full 27,225 vector in 2,025 values
    #   search_depth 2          the supervisor's look-ahead (imperfect on purpose)
  iterations: 6
  horizon: 700
  # D0: the supervisor drives 300 frames, half a lap (the paper's authors: two laps, 1200
  # frames). DAgger-only calibration on development tracks 5000-5019
  # (studies/driving_calibration.py): with 300 frames the D0 policy crashes 27.8 +- 4.9
  # times in 700 frames against the supervisor's 1.1, and DAgger reaches normalised
  # performance 0.87 +- 0.03 at iteration 6; with two laps the D0 policy crashes 11.7 +- 1.9
  # times and DAgger reaches 0.69 +- 0.07 (it ends at 4.4 crashes either way).
  demo_episodes: 1
  demo_horizon: 300
  sigma: 200.0
  sigma_r: 200.0
  # eps: the schema's default, null, the paper's rule: 0 for the 0-1 loss of a classifier
  # Each policy's cost: the mean crashes over 2 evaluation episodes of the full horizon from
  # start points anywhere along the lap. Measured with DAgger on development tracks 5000-5001
  # (docs/domains.md): SE / span 0.017 with 1, 0.012 with 2 (an estimable SE) at 1.8x an
  # iteration's roll-out time; k shorter episodes of T/k frames measure worse (0.028-0.040).
  # 1 episode would widen the figure band on fresh development tracks 5200-5219 by 1.24x for
  # DAgger (SHIV 1.00x), beyond the 5 % the rule allows: 2 stays (studies/evaluation_cuts.py,
  # rule 2; studies/results/evaluation_cuts.csv).
  eval_episodes: 2
  quick:
    iterations: 2
    horizon: 200
    demo_episodes: 1
    demo_horizon: 300
