defaults:
  - common
  - _self_
corpus: ${work}/annotated                # ground-truth 3D motion and the held-out split
audio_dir: ${work}/synth/audio           # the clips' own speech: <video>.wav, cut to each clip
split: test
max_segments: 20
systems: [ground_truth, ours, random, robot]
conditions: [text, speech]               # text: held-out text through the TTS; speech: the clips' own speech
libraries: ${work}/libraries
classifier: ${work}/models/classifier
word_selector: ${work}/models/word_selector
robot_library: null                      # null: ../shared/realdata/robot_library when present
encoder: null
fgd_ae: ${work}/models/fgd_ae            # from `tgt train fgd-ae` (its provenance is recorded with every FGD figure)
fps: 25
out: ${work}/eval
