defaults:
  - common
  - _self_
corpus: ${ws:heldout}/corpus             # ground-truth 3D of clips no model saw (`tgt demo` makes it: another seed)
audio_dir: ${ws:heldout}/audio           # the clips' own speech: <video>.wav, cut to each clip
split: all                               # test | val | train | all (every segment of `corpus`)
max_segments: 0                          # 0: every segment of the split (20 clips gave ratios 10-20 % off the 48-clip ones)
systems: [ground_truth, noise_floor, ours, ours_paper, random, robot]
                                         # yoon2019, gesticulator: the paper's baselines (baselines.* below;
                                         #   `tgt train baseline name=yoon2019|gesticulator` makes them)
                                         # noise_floor: training truth scored against the held-out truth
                                         # ours: the default preset; ours_paper: preset=paper (the authors')
                                         # <name>:<folder>: another system, a folder of <segment or take>.bvh,
                                         #   <segment or take>.npy (see npy below) or <segment>/motion.npz; scored
                                         #   on the clips' own speech (docs/evaluation.md, "Other systems")
seeds: null                              # generation seeds (mean ± sd over them); null: [seed]
bootstrap: 1000                          # paired bootstrap draws over clips for the 95 % intervals and `comparisons` (evaluation/bootstrap.py); 0: none
noise_floor_corpus: null                 # training truth for noise_floor (null: a workspace FGD autoencoder's training
                                         #   segments; the packaged extractor's corpus is not shipped: set it)
preset: default                          # settings of `ours` (generate.yaml keys below override it)
blend: null
join: null
smooth_sigma: null
window: null
sample: null
rest_pause_s: null
torso_sigma: null
no_gesture: null
beat_shorten: null
beat_max_speedup: null
conditions: [text, speech]               # text: held-out text through the TTS; speech: the clips' own speech
libraries: ${ws:libraries}
classifier: ${ws:classifier}
word_selector: ${ws:word_selector}
robot_library: null                      # null: ../shared/realdata/robot_library when present
encoder: null
fgd_ae: packaged                         # the FGD feature extractor: packaged (evaluation/models/fgd, the same in every
                                         #   install) | <folder> from `tgt train fgd-ae` (e.g. ${ws:fgd_ae}) | null: no
                                         #   FGD; its sha256 and kind are written into metrics.json
fgd_seeds: packaged                      # the ranking check: every system's FGD under the packaged extractor trained
                                         #   with 4 other seeds (evaluation/models/fgd_seeds) | <folder of extractors>
                                         #   | null: none
npy:                                     # what other systems' .npy joint arrays hold: (frames, joints, 3) or
                                         #   (frames, joints * 3)
  fps: null                              # their frame rate (a .npy has none; GENEA's are 30)
  skeleton: canonical                    # joint order: a skeleton of tgt_dataset/skeletons.py ...
  joints: null                           # ... or the joint names in order (a list, or a file of them)
  unit: m                                # m | cm | mm | inch | cmu
bvh_unit: auto                           # other systems' BVH: auto (from the rest pose, as ingest) | m | cm | mm | inch
baselines:                               # model folders of `tgt train baseline` for the systems yoon2019 and gesticulator
  yoon2019: null                         #   null: the workspace's, ${work}/models/baselines/yoon2019
  gesticulator: null                     #   null: ${work}/models/baselines/gesticulator
fps: 25
out: ${ws:eval}
