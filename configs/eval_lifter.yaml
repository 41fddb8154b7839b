defaults:
  - common
  - _self_
# tgt eval lifter: project 3D motion through held-out virtual cameras, lift it back, print MPJPE and P-MPJPE
# (mm, per joint and mean) beside a constant mean pose and "2D + mean depth", MPJVE (mm/frame) and lifted/true
# jerk and acceleration. Last line: MPJPE <mm> P-MPJPE <mm> MPJVE <mm/frame> jerk_ratio <x>
lifter: auto                   # auto: ${work}/models/lifter if it holds a lifter (tgt train lifter, tgt demo), else
                               # the packaged default (tgt_dataset/models/lifter); packaged; or a lifter folder
input: ${ws:synth}/corpus      # a corpus artifact (its `stream`) or a 3D file: .bvh, .csv (Kinect v2),
                               # .npz (Human3.6M); a list [a,b] scores them together
stream: 3d                     # pose stream of a corpus input
camera_seed: 20240             # held-out cameras: drawn from this seed, not the training one
cameras: {}                    # override some of the lifter's training camera ranges, e.g. cameras.yaw_deg=[-10,10]
max_poses: 20000               # evaluate at most this many poses (evenly spaced)
max_fps: 25                    # thin high-rate mocap to about this rate first; 0: the input's own rate (the
                               # lift chain takes any rate, docs/lifting.md "Frame rate and smoothing")
noisy: false                   # false: exact projected 2D (Martinez's protocol), confidence 1; true: detector
                               # noise realistic in time (the temporal lifter's training noise; the default for
                               # a frame lifter), the same for both models
chain: true                    # true: the whole `tgt lift` chain (2D cleaning, filters, 3D repair); false: the
                               # network alone
lift:                          # the `tgt lift` options of the chain (as in configs/lift.yaml), e.g. lift.smooth_3d=none
  min_confidence: 0.05
  upper_body_threshold: 0.5
  max_gap: 12
  outlier_sigma: 2.0
  outlier_span: 20
  outlier_min_2d: 0.25
  outlier_min_3d_m: 0.06
  exact_confidence: 1.0
  smooth_window: 5
  smooth_2d: none
  smooth_2d_lambda: 10.0
  smooth_3d: whittaker
  smooth_3d_lambda: 7.0
  smooth_3d_confidence_ref: 0.3
  smooth_3d_auto: false
  smooth_3d_gcv_factor: 1.0
  model_rate: true
  model_rate_tolerance: 0.1
  repair_depth_only: true
  smooth_3d_trunk_lambda: 0.0
  one_euro_min_cutoff: 1.0
  one_euro_beta: 0.5
  batch_size: 4096
chunk_frames: 250              # the motion is cut into pieces of at most this many frames, one camera each
upper_body: false              # true: pelvis and hips hidden from the lifter (the TED upper-body mode)
out: null                      # optional folder for metrics.json + per_joint.parquet
xy_from_2d: null               # null: as the lifter was trained; true/false overrides (x, y of seen joints from the 2D)
threads: 0                     # torch CPU threads; 0 = torch's default (one per core). 1 is faster on a busy machine
