defaults:
  - common
  - _self_
# tgt train lifter: learn 2D -> 3D from 3D motion seen through random TED-like virtual cameras.
data:                 # 3D corpus artifacts to train on (their `stream`), e.g. data=[dirA,dirB]
  - ${ws:synth}/corpus
out: ${ws:lifter}            # the lifter folder: model.pt, lifter.json, loss.png, history.json, _stage.json
stream: 3d            # pose stream holding the 3D motion (any skeleton mappable to canonical)
split_by: speaker     # speaker | video | segment: validation holds out whole speakers (or videos / segments)
val_fraction: 0.2     # share of the speakers (videos, segments) held out for validation and early stopping
preset: default       # default | paper: fills the keys below left null (docs/reproducing.md): model temporal / frame,
                      #   residual true / false, xy_from_2d true / false
model: null           # null: the preset's (temporal / frame) | frame: Martinez et al. 2017, one frame at a time | temporal: dilated temporal convolutions
                      # over the 2D sequence (VideoPose3D-style; docs/lifting.md, docs/decisions/temporal-lifter.md)
temporal:             # the temporal model (model=temporal)
  receptive_field: 27   # frames each output sees: 27 | 81 | 243 (3^(blocks+1))
  causal: false         # true: each frame from itself and the past only (online use); false: centred window
  channels: 128         # convolution channels
  dropout: 0.25
  chunk: 32             # output frames per training window
  velocity_weight: 1.0  # weight of the velocity (first difference) error in the loss
temporal_noise:       # detector corruption of whole 2D windows (model=temporal); lengths in shoulder widths,
                      # each window draws its own level in [0, value]
  jitter: 0.016         # white jitter sigma (x the joint's factor: wrists 1.8, nose 0.6)
  bias: 0.02            # slow correlated error sigma ...
  bias_s: 0.5           # ... its correlation time, seconds
  blur: 0.04            # elbow/wrist jitter per m/s of their speed
  drop_rate: 0.02       # per frame and joint: a dropout burst starts (elbows, wrists, hips, head, nose) ...
  drop_len: 3.0         # ... mean length, frames
  face_drop_prob: 0.25  # head or nose missing for a whole window
  swap_rate: 0.005      # per frame: a brief left/right swap starts (arms; 30% the whole body) ...
  swap_len: 1.8         # ... mean length, frames
  absent_rate: 0.003    # per frame: a burst of frames without the speaker starts
  upper_body_prob: 0.3  # legs out of frame for the window
  clean_prob: 0.1       # windows left exact with confidence 1
# network (Martinez et al. 2017; model=frame)
hidden: 1024          # units per layer
blocks: 2             # residual blocks of 2 x [Linear + BatchNorm + ReLU + Dropout]
dropout: 0.5
max_norm: 1.0         # max L2 norm of each weight row, enforced after every step (0 = off)
linear_skip: false    # extra linear 2D -> 3D path beside the network (not in the paper; see docs/lifting.md)
residual: null        # null: the preset's (true / false); true: predict the correction to "x, y from the 2D, depth from the mean pose" (not in the paper)
xy_from_2d: null      # null: the preset's (true / false); true: at use, x, y of joints seen in 2D come from the 2D, only depth from the network (not in the paper)
# optimisation
lr: 1.0e-3            # Adam learning rate
lr_decay: 0.96        # multiplied in every decay_steps steps
decay_steps: 2000
batch_size: 64
steps_per_epoch: 500  # an "epoch" is this many batches of freshly projected poses
max_epochs: 40
patience: 5           # early stopping: epochs without a better validation MPJPE
min_delta_mm: 0.1     # improvement that resets the patience
val_poses: 4000       # fixed validation views (one camera each)
stat_poses: 20000     # views drawn to compute the input/output z-score statistics
max_fps: 25           # high-rate mocap (BVH at 120 fps) is thinned to about this rate
cameras:              # TED-like virtual cameras around a speaker facing +z; each a [low, high] range
  distance_m: [2.0, 5.0]        # eye to look-at point, horizontally
  height_m: [0.2, 0.9]          # eye height above the pelvis
  target_height_m: [0.25, 0.55] # look-at point above the pelvis (about the chest)
  lateral_m: [-0.4, 0.4]        # look-at point sideways: the speaker off the image centre
  yaw_deg: [-40.0, 40.0]        # camera azimuth around the speaker (0 = straight in front)
  roll_deg: [-3.0, 3.0]
  focal_px: [1000.0, 3000.0]    # focal length in pixels at 1280x720
noise:                # detector-like corruption of the projected 2D
  jitter_px: 3.0        # per-pose Gaussian sigma drawn from U(0, jitter_px)
  drop_prob: 0.05       # each joint missing (neck and shoulders never: the normaliser needs them)
  face_drop_prob: 0.25  # head (needs both ears) and nose missing, each
  swap_prob: 0.02       # left/right elbows and wrists exchanged
  upper_body_prob: 0.3  # legs out of frame: pelvis and hips missing (the upper-body mode)
augment:              # 3D variation of each training pose before projection
  mirror_prob: 0.5      # left/right mirror
  bone_scale: 0.06      # each limb bone group (shoulders, upper arms, forearms) scaled by U(1-s, 1+s)
  trunk_scale: 0.25     # each trunk bone group (spine, neck, head, hips) scaled by U(1-s, 1+s): rigs differ most here
  body_scale: 0.1       # whole body scaled by U(1-s, 1+s)
  free_arm_prob: 0.25   # each arm given a new random pose anywhere it can reach (hanging, behind, overhead)
  arm_prob: 0.5         # each other arm varied with this probability ...
  arm_deg: 50.0         # ... rotated about the shoulder by up to this
  forearm_deg: 40.0     # ... and the forearm about the elbow by up to this
  lean_deg: 8.0         # upper body tilted forward/back and sideways by up to this
  joint_offset_m: 0.05  # each trunk joint moved on its own by up to this (arms 30%, vertical 1.5x): rigs and
                        # detectors place "the neck" or "the hips" differently, which must not read as depth
  neck_back_m: 0.03     # neck, head and nose moved back by this first (synthetic necks sit 2 cm in front of the
                        # shoulders, Kinect and BVH rigs' 0-2 cm behind them; docs/lifting.md)
  # the temporal model's windows only; both off: no better on the BVH files (docs/decisions/temporal-lifter.md)
  moving_arm_prob: 0.0  # each arm of a window replaced by a new moving arm (the synthetic speakers hold their hands
                        # in front; real people also let them hang and swing)
  rest_arm_share: 0.6   # ... of those, the share near the hanging rest pose, swinging as in a walk (the rest anywhere)
  twist_deg: 0.0        # upper body turned against the hips about the vertical by up to this, oscillating (walking)
threads: 0                     # torch CPU threads; 0 = torch's default (one per core). 1 is faster on a busy machine
