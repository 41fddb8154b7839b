defaults:
  - common
  - _self_
corpus: ${ws:annotated}                  # the corpus whose segments become BEAT takes (its 3D, words, gestures, audio)
out: ${ws:beat_export}                   # one folder: <take>.bvh, .wav, .TextGrid, .txt side by side, and takes.csv
stream: 3d                               # the pose stream written as BVH
audio: true                              # cut each take's speech from the corpus's audio (a video without: WARNING)
max_segments: 0                          # 0: every segment with that stream
