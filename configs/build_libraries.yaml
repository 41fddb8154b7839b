defaults:
  - common
  - _self_
corpus: ${ws:annotated}     # annotated 3D corpus artifact (a `tgt synth` output folder works too: its corpus/)
out: ${ws:libraries}        # written atomically: manifest.json, report.md, imagistic/, beat/, no_gesture/
preset: default             # default | paper (docs/reproducing.md): paper fills imagistic.k with 34 when null
split: auto                 # segments used: auto (train when the corpus has splits, else all) | train | val | test | all
library: all                # all | imagistic | beat | no_gesture (or a comma list): which libraries to build
stream: 3d                  # pose stream the gestures are cut from (canonical skeleton, root_rel_m, 3D)
fps: 25                     # library frame rate; a corpus at another rate is resampled to it
source: auto                # gestures used: auto (crowd:* consensus when present, else all) | all | a source name
encoder: null               # text encoder for the word embeddings: null = packaged MiniLM, a local BERT folder, or tiny
encoder_batch: 32           # sentences per encoder batch
progress: true              # progress bars
limits:                     # what each library accepts; the rest is listed in <library>/rejects.parquet
  imagistic: {min_seconds: 0.4, max_seconds: 10.0, max_missing: 0.2}   # max_missing: fraction of frames
  beat: {min_seconds: 0.4, max_seconds: 10.0, max_missing: 0.2}        #   with an arm or torso joint missing
  no_gesture: {min_seconds: 0.4, max_seconds: 12.0, max_missing: 0.2}
energy:                     # motion-energy smoothing for keyframes (LabanEditor's "total" algorithm)
  window: 31                # Gaussian window in frames (odd)
  sigma: 5.0                # Gaussian sigma in frames
beat:
  min_keyframes: 1          # beats with fewer interior energy peaks are rejected
  max_keyframes: 16         # ... and with more
imagistic:
  k: null                   # number of clusters; null = the preset's: the k of highest silhouette in [k_min, k_max] / 34
  k_min: 10                 # range searched (the paper's library had 34 clusters)
  k_max: 60
  representation: wrists    # wrists (positions in the body frame / arm length) | bones (arm bone directions)
  parametrisation: arclength  # arclength (points evenly along the path: timing-free) | time
  crop: 0.7                 # keep the stroke region: frames at least this fraction of the largest distance
                            #   from both the first and the last pose (0 = the whole gesture)
  steps: 16                 # points per trajectory
  mirror: none              # none | dominant (mirror left-handed gestures onto the right hand)
  silhouette_sample: 3000   # gestures sampled (seeded) to score each k
executor: local             # how the gestures are cut, one video per task: local (a pool of `workers`) | ray
ray_address: null           # with executor=ray: join this running cluster (docs/executor.md)
