# @package _global_
# Driving simulator on HOG features (paper Sec. VI-A.1, Fig. 3, Fig. 6, Table I).
# A car at unit speed on a polygonal track steers -15, 0 or +15 degrees; leaving the road is a
# crash (counted, then the car is put back on the road). Cost: crashes in the roll-out.
defaults:
  - /schema/domain/domain@domain
  # The paper's policy: scikit-learn's LinearSVC, C = 0.01 (fast on the compact HOG below;
  # policy=gram_linear_svm solves a hinge-loss linear SVM in its dual on the Gram matrix).
  - override /policy: linear_svm
  - _self_

domain:
  name: driving
  env:
    _target_: shiv.domains.driving.DrivingEnv
    track_perimeter: 600.0        # one lap is about 600 frames
    road_width: 6.0
    heading_noise_deg: 3.0        # a small random turn per frame (0: the paper's noiseless car)
    view: car_north               # car | car_north | track: what the 125x125 frame shows
    render_size: 250              # rendered, then cv2.pyrDown to 125x125
    view_extent: 30.0
    hog_win_size: 40              # 40/8/8/8, 9 bins: 27,225 features (the paper: 27,926)
    hog_block_size: 8             # the authors' code: win 32, block 16 -> 46,656 features
    hog_block_stride: 8
    hog_cell_size: 8
    hog_nbins: 9
    hog_win_stride: 8
    hog_compact: true             # each distinct block once, x sqrt(windows holding it): exact
                                  # inner products of the full 27,225 vector in 2,025 values
    search_depth: 2               # the supervisor's look-ahead (imperfect on purpose)
  iterations: 6
  horizon: 700
  demo_episodes: 1                # D0: the supervisor drives two laps
  demo_horizon: 1200
  sigma: 200.0
  sigma_r: 200.0
  eps: null                       # 0-1 loss: eps = 0
  quick:
    iterations: 2
    horizon: 200
    demo_episodes: 1
    demo_horizon: 300
