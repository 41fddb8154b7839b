defaults:
  - common
  - _self_
# tgt lift: a corpus's detector 2D -> a corpus with lifted 3D ("3d", canonical, root_rel_m), report.parquet
# and kinect/<segment>.csv for LabanEditor.
corpus: ${ws:corpus}           # corpus artifact with a 2D stream (openpose_body25, openpose_coco18, yoon_8, canonical)
lifter: auto                   # auto: ${work}/models/lifter if it holds a lifter (tgt train lifter, tgt demo), else
                               # the packaged default (tgt_dataset/models/lifter); packaged; or a lifter folder
out: ${ws:lifted}              # the lifted corpus: an overlay holding the new "3d" (the input's own "3d" reads as "3d_input")
stream: 2d                     # the 2D pose stream to lift
image_width: null              # pixels of the source video: normalised 2D (0..1 of the frame, space image_norm)
image_height: null             #   is scaled to them; null: as the corpus's ingest recorded, else normalised 2D is refused
kinect: true                   # also write kinect/<segment>.csv (Kinect v2 joint CSV, ms timestamps)
kinect_depth_m: 2.5            # where the pelvis sits in front of the virtual Kinect, metres
min_confidence: 0.05           # 2D joints at or below this confidence count as missing
upper_body_threshold: 0.5      # mean pelvis/hip confidence over a clip below this: legs from the mean pose
max_gap: 12                    # frames: longer 2D gaps are not interpolated (the lifter fills them)
outlier_sigma: 2.0             # outliers: beyond n sigma of an exponentially weighted mean (2D and 3D) ...
outlier_span: 20               # ... of this span in frames ...
outlier_min_2d: 0.25           # ... and further than this many neck-to-shoulder lengths (2D) ...
outlier_min_3d_m: 0.06         # ... or this many metres (3D) from it
exact_confidence: 1.0          # 2D joints at or above this confidence are exact (mocap projected, eval lifter):
                               # never 2D outliers; above 1 (e.g. 2): test every joint (before issue 27)
smooth_window: 5               # Savitzky-Golay window (order 2) of smooth_3d=savgol; 0 or 1 = off
smooth_2d: none                # filter of the 2D before lifting: none | whittaker | one_euro | savgol
smooth_2d_lambda: 10.0         # Whittaker smoothness of the 2D (larger = smoother; docs/lifting.md)
preset: default                # default | paper (docs/reproducing.md): fills smooth_3d when null (whittaker / none);
                               #   paper also refuses a lifter that is not a frame-wise one (Martinez et al.)
smooth_3d: null                # null: the preset's; filter of the lifted 3D: none | whittaker | one_euro | savgol (measured:
                               # docs/decisions/temporal-lifter.md)
smooth_3d_lambda: 7.0          # Whittaker smoothness of the 3D (frames at the lifter's rate, 25 fps; scaled at others)
smooth_3d_confidence_ref: 0.3  # smooth_3d_lambda holds at this median (1 - confidence) of a clip's 2D; surer
                               # clips less (exact 2D: none), less sure up to 3x more; 0 = off
smooth_3d_auto: false          # instead: the 3D smoothness per clip by GCV on the 2D (measured worse) ...
smooth_3d_gcv_factor: 1.0      # ... times this (docs/lifting.md, "Frame rate and smoothing")
model_rate: true               # the temporal network sees the 2D resampled to the rate it was trained at ...
model_rate_tolerance: 0.1      # ... unless the clip's rate is within this fraction of it (24 fps goes in as it is)
repair_depth_only: true        # xy_from_2d lifters: the 3D outlier repair tests and replaces only the depth of
                               # joints seen in 2D (their x, y are the 2D's); false: x, y, z (before issue 27)
smooth_3d_trunk_lambda: 0.0    # Whittaker smoothness of the trunk joints (spine, neck, shoulders, hips); 0 = as
                               # smooth_3d_lambda (measured, not adopted: docs/decisions/temporal-lifter.md)
one_euro_min_cutoff: 1.0       # One-Euro: cutoff at rest, Hz ...
one_euro_beta: 0.5             # ... raised by this per (shoulder length, or metre) per second of speed
truth: null                    # optional corpus with the true 3D of the same segments (e.g. ${work}/synth/corpus):
                               # report.parquet then scores each segment (MPJPE, P-MPJPE, MPJVE, jerk ratio)
truth_stream: 3d               # its 3D stream
batch_size: 4096               # poses per network call
xy_from_2d: null               # null: as the lifter was trained; true/false overrides (x, y of seen joints from the 2D)
threads: 0                     # torch CPU threads; 0 = torch's default (one per core) with workers=1, one per
                               # worker process otherwise (the videos are the parallelism). 1 is faster on a busy machine
executor: local                # local (this process, or a pool of `workers`) | ray (docs/executor.md): each video a task
ray_address: null              # with executor=ray: join this running cluster (ray start --head) instead of a local one
gpus_per_task: 0.0             # with executor=ray on a cluster with GPUs: each task's share of one (e.g. 0.25); 0 = CPU
resume: auto                   # auto (on with executor=ray) | true | false: finished videos kept in .<out>.partial-<key>/
                               # beside out, so the same command after a crash redoes only the others
