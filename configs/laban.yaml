# tgt laban: 3D motion -> a Labanotation score (LabanEditor's algorithm; docs/motion.md)
defaults:
  - common
  - _self_
input: ???               # a Kinect v2 CSV, a BVH file, or a corpus directory (then give segment)
output: ???              # the score file to write
algorithm: total         # total (motion-energy keyframes, LabanEditor's default) | naive (every frame)
segment: null            # segment id when input is a corpus directory; all: every segment, output= a folder
                         # (scores/<segment>.json + scores.parquet), one video per task of the executor
window: 31               # Gaussian window of the energy smoothing, frames (odd)
sigma: 5                 # Gaussian sigma, frames
body_frame: per_frame    # per_frame (LabanEditor "every") | first_frame (LabanEditor "first")
format: laban_json       # laban_json | laban_txt | gesturebot | auto (by output suffix: .txt, .gesturebot.json)
include_first: false     # also keep frame 0 as a keyframe (LabanEditor means to, but its JSON loses it)
bvh_unit: auto           # BVH input: the file's unit (auto | m | cmu | inch | cm | mm), as ingest's bvh_unit
executor: local          # segment=all: local (a pool of `workers`) | ray (docs/executor.md)
ray_address: null        # segment=all with executor=ray: join this running cluster
